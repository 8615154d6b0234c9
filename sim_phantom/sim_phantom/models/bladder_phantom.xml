<!-- Dynamic bladder phantom (paper Sec. IV-A, Fig. 7b): an agar-gelatin block with a double
     water-balloon lumen filled and emptied through a syringe line, so that lumen volume and probe
     contact change together. The block sits on a vertical slide joint (equilibrium stiffness of the
     gel); the lumen volume lifts its surface (sim_phantom/world.py). The lumen itself is a
     non-colliding ellipsoid whose size follows the volume (the B-mode synthesizer images it).
     Numbers: README.md. -->
<mujoco model="bladder_phantom">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>
  <include file="fr5_probe.xml"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <worldbody>
    <light pos="-0.5 -0.6 1.5" dir="0 0.3 -1"/>
    <geom name="floor" type="plane" size="1.5 1.5 0.01" rgba="0.3 0.32 0.35 1"
          contype="0" conaffinity="0"/>
    <geom name="table" type="box" size="0.2 0.16 0.1135" pos="-0.497 -0.102 0.1135"
          rgba="0.55 0.45 0.35 1" contype="0" conaffinity="0"/>
    <body name="gel" pos="-0.497 -0.102 0.257" gravcomp="1">
      <joint name="gel_z" type="slide" axis="0 0 1" stiffness="640" damping="60"
             springref="0" range="-0.05 0.05"/>
      <!-- Gel block 160 x 120 x 60 mm; its top is 5 mm below the probe at home. -->
      <geom name="gel" type="box" size="0.08 0.06 0.03" mass="1.2" rgba="0.95 0.9 0.75 0.5"
            contype="1" conaffinity="1" condim="3" friction="0.2 0.005 0.0001"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <site name="gel_top" pos="0 0 0.03" size="0.003"/>
      <!-- Lumen centre 32 mm below the gel surface; world.py sets its radii from the volume. -->
      <geom name="lumen" type="ellipsoid" size="0.026 0.02 0.018" pos="0 0 -0.002"
            rgba="0.1 0.2 0.6 0.6" contype="0" conaffinity="0" mass="0"/>
    </body>
  </worldbody>

  <keyframe>
    <key name="home" qpos="0 -1.5707963 1.5707963 -1.5707963 -1.5707963 0 0"
         ctrl="0 -1.5707963 1.5707963 -1.5707963 -1.5707963 0"/>
  </keyframe>
</mujoco>
