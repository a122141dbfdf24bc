<robot name="r"><link name="a"><visual><geometry><box size="100 100 100"/></geometry></visual></link></robot>
