<robot name="three">
  <link name="palm"><collision><origin xyz="0 0 0.01"/><geometry><box size="0.03 0.1 0.02"/></geometry></collision></link>
  
  <link name="a_base"/>
  <joint name="a_j0" type="revolute"><parent link="palm"/><child link="a_base"/>
    <origin xyz="0 0.03 0.02"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3" effort="1" velocity="1"/></joint>
  <link name="a_proximal"><collision><origin xyz="0 0 0.025"/><geometry><box size="0.016 0.016 0.05"/></geometry></collision></link>
  <joint name="a_j1" type="revolute"><parent link="a_base"/><child link="a_proximal"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="a_distal"><collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="a_j2" type="revolute"><parent link="a_proximal"/><child link="a_distal"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="a_j1" multiplier="0.8" offset="0"/></joint>
  <link name="a_tip"><collision><geometry><sphere radius="0.009"/></geometry></collision></link>
  <joint name="a_tipj" type="fixed"><parent link="a_distal"/><child link="a_tip"/><origin xyz="0 0 0.04"/></joint>
  <link name="b_base"/>
  <joint name="b_j0" type="revolute"><parent link="palm"/><child link="b_base"/>
    <origin xyz="0 -0.03 0.02"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3" effort="1" velocity="1"/></joint>
  <link name="b_proximal"><collision><origin xyz="0 0 0.025"/><geometry><box size="0.016 0.016 0.05"/></geometry></collision></link>
  <joint name="b_j1" type="revolute"><parent link="b_base"/><child link="b_proximal"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="b_distal"><collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="b_j2" type="revolute"><parent link="b_proximal"/><child link="b_distal"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="b_j1" multiplier="0.8" offset="0"/></joint>
  <link name="b_tip"><collision><geometry><sphere radius="0.009"/></geometry></collision></link>
  <joint name="b_tipj" type="fixed"><parent link="b_distal"/><child link="b_tip"/><origin xyz="0 0 0.04"/></joint>
  <link name="c_base"/>
  <joint name="c_j0" type="revolute"><parent link="palm"/><child link="c_base"/>
    <origin xyz="0 0.0 0.02"/><axis xyz="1 0 0"/><limit lower="-0.3" upper="0.3" effort="1" velocity="1"/></joint>
  <link name="c_proximal"><collision><origin xyz="0 0 0.025"/><geometry><box size="0.016 0.016 0.05"/></geometry></collision></link>
  <joint name="c_j1" type="revolute"><parent link="c_base"/><child link="c_proximal"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
  <link name="c_distal"><collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision></link>
  <joint name="c_j2" type="revolute"><parent link="c_proximal"/><child link="c_distal"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="1.5" effort="1" velocity="1"/>
    <mimic joint="c_j1" multiplier="0.8" offset="0"/></joint>
  <link name="c_tip"><collision><geometry><sphere radius="0.009"/></geometry></collision></link>
  <joint name="c_tipj" type="fixed"><parent link="c_distal"/><child link="c_tip"/><origin xyz="0 0 0.04"/></joint>
</robot>