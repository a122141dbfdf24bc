<robot name="r"><link name="a"><visual><geometry><box size="0.01 0.02 0.03"/></geometry></visual></link><link name="b"><visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="1.01" length="1.02"/></geometry></visual></link>
<joint name="j" type="prismatic"><axis xyz="0 0 1"/><limit lower="-5.01" upper="0.02"/><parent link="a"/><child link="b"/></joint></robot>
