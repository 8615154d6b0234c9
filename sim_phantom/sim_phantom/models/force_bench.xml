<!-- Force bench (paper Sec. IV-A, Fig. 7a): a torso mannequin whose abdominal pad rests on an
     inflatable tube driven by a 500 mL syringe. The pad is a body on a vertical slide joint: its
     spring is the pad's equilibrium stiffness, its spring reference is lifted by the tube volume,
     and a Maxwell branch (applied in sim_phantom/world.py) gives the pad's relaxation. Numbers:
     README.md. -->
<mujoco model="force_bench">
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
    <!-- Mannequin torso under the pad (static, visual). -->
    <geom name="torso" type="box" size="0.17 0.13 0.1215" pos="-0.497 -0.102 0.1215"
          rgba="0.85 0.72 0.62 1" contype="0" conaffinity="0"/>
    <!-- Inflatable tube between the torso and the pad (visual; its height follows the syringe). -->
    <geom name="tube" type="capsule" size="0.012 0.12" pos="-0.497 -0.102 0.255"
          quat="0.70710678 0 0.70710678 0" rgba="0.2 0.5 0.9 0.6" contype="0" conaffinity="0"/>
    <body name="pad" pos="-0.497 -0.102 0.267" gravcomp="1">
      <joint name="pad_z" type="slide" axis="0 0 1" stiffness="374.2" damping="40"
             springref="0" range="-0.05 0.05"/>
      <geom name="pad" type="box" size="0.15 0.10 0.02" mass="0.3" rgba="0.9 0.78 0.68 1"
            contype="1" conaffinity="1" condim="3" friction="0.3 0.005 0.0001"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <site name="pad_top" pos="0 0 0.02" size="0.003"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- Probe 5 mm above the pad, pointing straight down (flange rpy 180, 0, 90 deg). -->
    <key name="home" qpos="0 -1.5707963 1.5707963 -1.5707963 -1.5707963 0 0"
         ctrl="0 -1.5707963 1.5707963 -1.5707963 -1.5707963 0"/>
  </keyframe>
</mujoco>
