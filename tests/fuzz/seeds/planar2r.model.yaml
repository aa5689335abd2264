format: twincal-corrected-model
version: 1
model: hybrid
outputs: position-rotation
kernel: {type: squared-exponential, ard: false, shared: false}
kernels:
  - [0.095305833815179472, 4.6051701859880918, -11.512925464970229]
  - [0.097179280846635505, 4.6051701859880918, -11.512925464970229]
  - [0.48822624912783413, 4.6051701859880918, -11.512925464970229]
  - [2.0300415180277622, 4.0328525809066855, -10.86091737019677]
  - [2.204845618365646, 3.0502031612707685, -11.512925464970229]
  - [2.363321160658423, 4.0304972689052931, -10.777213955258883]
base_urdf: |
  <?xml version="1.0"?>
  <robot name="planar2r">
    <link name="base">
      <inertial>
        <origin xyz="0 0 -0.070000000000000007" rpy="0 0 0"/>
        <mass value="1.2723450247038668"/>
        <inertia ixx="0.0011769191478510769" ixy="0" ixz="0" iyy="0.0011769191478510769" iyz="0" izz="0.0015904312808798337"/>
      </inertial>
      <visual>
        <origin xyz="0 0 -0.070000000000000007" rpy="0 -0 0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/base.stl" scale="1 1 1"/></geometry>
      </visual>
      <collision>
        <origin xyz="0 0 -0.070000000000000007" rpy="0 -0 0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/base.stl" scale="1 1 1"/></geometry>
      </collision>
    </link>
    <link name="link1">
      <inertial>
        <origin xyz="0.5 0 0" rpy="0 0 0"/>
        <mass value="7.6340701482231976"/>
        <inertia ixx="0.003435331566700439" ixy="0" ixz="0" iyy="0.63789017813528337" iyz="0" izz="0.63789017813528337"/>
      </inertial>
      <visual>
        <origin xyz="0.48999999999999999 0 0" rpy="0 1.5707963267948966 -0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/link1.stl" scale="1 1 1"/></geometry>
      </visual>
      <collision>
        <origin xyz="0.48999999999999999 0 0" rpy="0 1.5707963267948966 -0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/link1.stl" scale="1 1 1"/></geometry>
      </collision>
    </link>
    <link name="link2">
      <inertial>
        <origin xyz="0.5 0 0" rpy="0 0 0"/>
        <mass value="7.6340701482231976"/>
        <inertia ixx="0.003435331566700439" ixy="0" ixz="0" iyy="0.63789017813528337" iyz="0" izz="0.63789017813528337"/>
      </inertial>
      <visual>
        <origin xyz="0.51000000000000001 0 0" rpy="0 1.5707963267948966 -0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/link2.stl" scale="1 1 1"/></geometry>
      </visual>
      <collision>
        <origin xyz="0.51000000000000001 0 0" rpy="0 1.5707963267948966 -0"/>
        <geometry><mesh filename="file:///work/wt-robust/meshes/planar2r/link2.stl" scale="1 1 1"/></geometry>
      </collision>
    </link>
    <link name="tool"/>
    <joint name="j1" type="revolute">
      <parent link="base"/>
      <child link="link1"/>
      <origin xyz="1.3519779807950254 0.74197859943078481 2.0913755978872774e-08" rpy="3.4364812507071281e-08 -3.372014182048601e-08 9.8607613152626541e-32"/>
      <axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="50" velocity="2"/>
    </joint>
    <joint name="j2" type="revolute">
      <parent link="link1"/>
      <child link="link2"/>
      <origin xyz="0.13824095130297387 0.033156813690879298 0" rpy="6.4260727008866606e-11 -9.7178241768927112e-10 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="50" velocity="2"/>
    </joint>
    <joint name="tool_fixed" type="fixed">
      <parent link="link2"/>
      <child link="tool"/>
      <origin xyz="-0.49051897396942251 -0.27463352301860355 0" rpy="-3.4969128454464035e-08 3.4551306043345542e-08 -0.27500000000000102"/>
    </joint>
  </robot>
measurements:
  - [0, -0, 1, 0.5, 0, 1, 0, 0, 0, 0]
  - [0.10000000000000001, -0.050000000000000003, 1.01, 0.48999999999999999, 0, 1, 0, 0, 0, 0]
  - [0.20000000000000001, -0.10000000000000001, 1.02, 0.47999999999999998, 0, 1, 0, 0, 0, 0]
  - [0.29999999999999999, -0.14999999999999999, 1.03, 0.46999999999999997, 0, 1, 0, 0, 0, 0]
  - [0.40000000000000002, -0.20000000000000001, 1.04, 0.46000000000000002, 0, 1, 0, 0, 0, 0]
  - [0.5, -0.25, 1.05, 0.45000000000000001, 0, 1, 0, 0, 0, 0]
  - [0.59999999999999998, -0.29999999999999999, 1.0600000000000001, 0.44, 0, 1, 0, 0, 0, 0]
  - [0.69999999999999996, -0.34999999999999998, 1.0700000000000001, 0.42999999999999999, 0, 1, 0, 0, 0, 0]
  - [0.80000000000000004, -0.40000000000000002, 1.0800000000000001, 0.41999999999999998, 0, 1, 0, 0, 0, 0]
  - [0.90000000000000002, -0.45000000000000001, 1.0900000000000001, 0.40999999999999998, 0, 1, 0, 0, 0, 0]
  - [1, -0.5, 1.1000000000000001, 0.40000000000000002, 0, 1, 0, 0, 0, 0]
  - [1.1000000000000001, -0.55000000000000004, 1.1100000000000001, 0.39000000000000001, 0, 1, 0, 0, 0, 0]
