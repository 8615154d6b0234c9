<!-- Fairino FR5 with the probe assembly (F/T sensor, printed mount, convex probe), written from the
     standard DH table (shared/reference/fr5_protocol.md §4.1). Every body frame is the DH frame of
     its joint, so joint i turns about the local z axis of body link<i>. Numbers: README.md. -->
<mujoco model="fr5_probe">
  <default>
    <default class="fr5">
      <joint axis="0 0 1" damping="2" armature="0.1"/>
      <position kp="30000" kv="600" forcerange="-150 150"/>
      <geom type="capsule" contype="0" conaffinity="0" group="1" rgba="0.82 0.82 0.85 1"/>
      <default class="wrist">
        <joint damping="0.5" armature="0.02"/>
        <position kp="4000" kv="80" forcerange="-28 28"/>
      </default>
    </default>
    <default class="probe">
      <geom contype="0" conaffinity="0" group="1" rgba="0.15 0.15 0.18 1"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <geom class="fr5" type="cylinder" size="0.065 0.04" pos="0 0 0.04" mass="1.62"/>
      <body name="link1" gravcomp="1">
        <joint class="fr5" name="j1" range="-3.0543 3.0543"/>
        <geom class="fr5" size="0.06" fromto="0 0 0.04 0 0 0.152" mass="4.38"/>
        <body name="link2" pos="0 0 0.152" quat="0.70710678 0.70710678 0 0" gravcomp="1">
          <joint class="fr5" name="j2" range="-4.6251 1.4835"/>
          <geom class="fr5" size="0.055" fromto="0 0 0 -0.425 0 0" mass="14.46"/>
          <body name="link3" pos="-0.425 0 0" gravcomp="1">
            <joint class="fr5" name="j3" range="-2.8274 2.8274"/>
            <geom class="fr5" size="0.045" fromto="0 0 0 -0.395 0 0" mass="7.67"/>
            <body name="link4" pos="-0.395 0 0" gravcomp="1">
              <joint class="wrist" name="j4" range="-4.6251 1.4835"/>
              <geom class="fr5" size="0.04" fromto="0 0 0 0 0 0.102" mass="1.63"/>
              <body name="link5" pos="0 0 0.102" quat="0.70710678 0.70710678 0 0" gravcomp="1">
                <joint class="wrist" name="j5" range="-3.0543 3.0543"/>
                <geom class="fr5" size="0.04" fromto="0 0 -0.02 0 0 0.102" mass="1.58"/>
                <body name="link6" pos="0 0 0.102" quat="0.70710678 -0.70710678 0 0" gravcomp="1">
                  <joint class="wrist" name="j6" range="-3.0543 3.0543"/>
                  <geom class="fr5" type="cylinder" size="0.04 0.045" pos="0 0 0.055" mass="0.55"/>
                  <body name="flange" pos="0 0 0.1" gravcomp="1">
                    <site name="flange" size="0.005"/>
                    <!-- F/T sensor housing (arm side, PX6D-like: 70 mm x 35 mm, 0.25 kg). -->
                    <geom class="probe" type="cylinder" size="0.035 0.0175" pos="0 0 0.0175"
                          mass="0.25" rgba="0.5 0.5 0.55 1"/>
                    <!-- Tool side: everything the sensor weighs. The force/torque sensors read the
                         interaction between this body and the flange at ft_site. -->
                    <body name="probe" pos="0 0 0.035">
                      <site name="ft_site" size="0.004"/>
                      <geom class="probe" name="mount" type="cylinder" size="0.03 0.02"
                            pos="0 0 0.02" mass="0.12" rgba="0.9 0.9 0.9 1"/>
                      <geom class="probe" name="probe_body" type="box" size="0.026 0.014 0.045"
                            pos="0 0 0.085" mass="0.16"/>
                      <!-- Convex (C10UR-like) face: a capsule across the lateral (x) axis whose
                           lowest line is the TCP, 150 mm below ft_site (185 mm below the flange). -->
                      <geom name="probe_face" type="capsule" size="0.012 0.011"
                            pos="0 0 0.138" quat="0.70710678 0 0.70710678 0" mass="0.02"
                            contype="1" conaffinity="1" condim="3" friction="0.3 0.005 0.0001"
                            rgba="0.25 0.25 0.3 1"/>
                      <site name="tcp" pos="0 0 0.15" size="0.003" rgba="1 0 0 1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="fr5" name="a1" joint="j1" ctrlrange="-3.0543 3.0543"/>
    <position class="fr5" name="a2" joint="j2" ctrlrange="-4.6251 1.4835"/>
    <position class="fr5" name="a3" joint="j3" ctrlrange="-2.8274 2.8274"/>
    <position class="wrist" name="a4" joint="j4" ctrlrange="-4.6251 1.4835"/>
    <position class="wrist" name="a5" joint="j5" ctrlrange="-3.0543 3.0543"/>
    <position class="wrist" name="a6" joint="j6" ctrlrange="-3.0543 3.0543"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
  </sensor>
</mujoco>
