<!--
  The contourlab arm in MuJoCo, for the plant-speed comparison of `tools/mujoco/bench.py`.

  The two links of Table 3.1 (Ozdamar 2016) in the horizontal plane (no gravity: the real arm
  moves in a horizontal plane), masses and link inertias about their centres, rotor inertias as
  joint armature, the 0.5 kg tool as a 10 mm sphere at the end of link 2. Hinge joints with
  frictionloss (the rig's Coulomb torques) and damping (its viscous coefficients), as in
  assets/rig.toml. The tool presses into the corner between a box and a cylinder (two contacts,
  like the thesis workpiece's final corner) under a constant joint torque. dt 1 ms.
-->
<mujoco model="contourlab-arm">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 0"/>
  <default>
    <geom contype="1" conaffinity="1" friction="0.05 0.005 0.0001"/>
  </default>
  <worldbody>
    <!-- The workpiece: a box whose lower face is 20 mm beyond the tool at home, and a
         cylinder (axis z) to its left. -->
    <geom name="box" type="box" pos="-0.05 0.435 0" size="0.08 0.02 0.02"/>
    <geom name="cylinder" type="cylinder" pos="-0.075 0.38 0" size="0.03 0.02"/>
    <body name="link1" pos="0 0 0" euler="0 0 0.5235987755982988">
      <joint name="shoulder" type="hinge" axis="0 0 1" armature="0.167"
             frictionloss="2.590598379329285" damping="1.7877700332415905"/>
      <!-- m1 = 18.94 kg at lc1 = 0.2737 m, I1 = 0.67 kg m^2 about the centre. -->
      <inertial pos="0.2737 0 0" mass="18.94" diaginertia="0.01 0.67 0.67"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.02" contype="0" conaffinity="0"/>
      <body name="link2" pos="0.4 0 0" euler="0 0 2.0943951023931953">
        <joint name="elbow" type="hinge" axis="0 0 1" armature="0.019"
               frictionloss="1.1539641132919594" damping="0.39455401935823825"/>
        <!-- m2 = 3.51 kg at lc2 = 0.1691 m, I2 = 0.07 kg m^2. -->
        <inertial pos="0.1691 0 0" mass="3.51" diaginertia="0.001 0.07 0.07"/>
        <geom type="capsule" fromto="0 0 0 0.35 0 0" size="0.015" contype="0" conaffinity="0"/>
        <!-- The tool: 0.5 kg, 10 mm radius, at l2 = 0.37 m. -->
        <body name="tool" pos="0.37 0 0">
          <geom name="tool" type="sphere" size="0.01" mass="0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="shoulder" gear="1"/>
    <motor name="tau2" joint="elbow" gear="1"/>
  </actuator>
</mujoco>
