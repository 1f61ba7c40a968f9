<robot name='x'><link name='base'/><joint name='j1' type='revolute'><parent link='base'/><child link='tool'/></joint></robot
