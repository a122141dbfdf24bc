<robot name="r"><link name="a"><visual><geometry><box size="0.01 0.02 0.03"/></geometry></visual></link><link name="b"><visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.01" length="0.02"/></geometry></visual></link>
<joint name="j" type="revolute"><axis xyz="0 -1e20 0"/><limit lower="-1" upper="1"/><parent link="a"/><child link="b"/></joint></robot>
