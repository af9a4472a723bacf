<!--
  The planar right arm and hand of Rosenbaum, Meulenbroek, Vaughan & Jansen (2001), Table 1.

  Nine hinges about the vertical (z) axis.  Every joint angle is the counter-clockwise rotation
  of its distal segment relative to the straight-on extension of the proximal segment (Craig
  1986), so each body's +x axis runs along its segment.  The shoulder angle is measured from
  the world +x axis (parallel to the table's near edge).  Segment lengths are the article's:
  they are the body offsets below.  Lengths in metres, angles in degrees.

  Frames: x to the right along the near edge, y away from the body, z up.  The table top is
  z = 0; the arm moves in the plane z = 0.045 (see docs/model.md).
-->
<mujoco model="prehension_arm">
  <compiler angle="degree" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint type="hinge" axis="0 0 1" damping="0.05"/>
      <site size="0.004" rgba="1 0.2 0.2 1" group="4"/>
      <position inheritrange="1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" material="skin"/>
        <default class="visual_pad">
          <geom type="sphere" size="0.005" material="pad"/>
        </default>
      </default>
      <default class="collision">
        <!-- Arm collision geoms: contype/conaffinity bit 0.  They do not touch the table
             (bit 1), which lies below the plane of the arm anyway. -->
        <geom type="capsule" contype="1" conaffinity="1" group="3" condim="4"
              friction="1.0 0.02 0.001" solref="0.004 1" solimp="0.95 0.99 0.001"
              priority="1" rgba="0.6 0.6 0.9 0.4"/>
      </default>
      <!-- Gains (docs/model.md): kp = I_max w^2 and kv = 2 z sqrt(kp I_max) with w = 240 rad/s and
           z = 0.6 at each joint's largest inertia I_max (link inertia over the workspace plus
           armature), so every servo lags its target by kv/kp = 5 ms: a 1 s bell-shaped reach is
           tracked within about 0.5 deg RMS.  Armature evens out the posture-dependent inertia
           and keeps w * timestep below 0.45 (stable with implicitfast at 1 ms).  forcerange is a
           human-like torque limit; it only binds on steps and impacts, not on planned reaches. -->
      <default class="proximal">
        <joint damping="0.5"/>
        <default class="shoulder">
          <joint range="-60 110" armature="0.05"/>
          <position kp="28000" kv="140" forcerange="-120 120"/>
        </default>
        <default class="elbow">
          <joint range="0 160" armature="0.03"/>
          <position kp="5800" kv="29" forcerange="-80 80"/>
        </default>
      </default>
      <default class="wrist">
        <joint range="-60 60" armature="0.003" damping="0.05"/>
        <position kp="340" kv="1.7" forcerange="-20 20"/>
      </default>
      <default class="digit">
        <joint armature="0.001" damping="0.002"/>
        <position kp="60" kv="0.3" forcerange="-1.5 1.5"/>
        <default class="thumb_base">
          <joint range="15 50"/>
          <position kp="95" kv="0.47"/>
        </default>
        <default class="index_mcp">
          <joint range="0 35"/>
        </default>
        <default class="index_proximal">
          <joint range="0 40"/>
        </default>
        <default class="index_distal">
          <joint range="0 45"/>
        </default>
        <default class="thumb_proximal">
          <joint range="-40 0"/>
        </default>
        <default class="thumb_distal">
          <joint range="-45 0"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="skin" rgba="0.87 0.68 0.55 1" specular="0.2" shininess="0.3"/>
    <material name="sleeve" rgba="0.25 0.35 0.55 1" specular="0.1"/>
    <material name="pad" rgba="0.85 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <!-- Shoulder: 18 cm right of the body midline, at the table's near edge. -->
    <body name="upper_arm" pos="0.18 0 0.045" childclass="arm">
      <inertial pos="0.13 0 0" mass="2.0" diaginertia="0.0015 0.016 0.016"/>
      <joint name="shoulder" class="shoulder"/>
      <geom name="upper_arm_visual" class="visual" fromto="0 0 0 0.30 0 0" size="0.04"
            material="sleeve"/>
      <geom name="upper_arm_collision" class="collision" fromto="0 0 0 0.30 0 0" size="0.04"/>
      <site name="shoulder_site" pos="0 0 0"/>
      <body name="forearm" pos="0.30 0 0">
        <inertial pos="0.11 0 0" mass="1.2" diaginertia="0.0007 0.0065 0.0065"/>
        <joint name="elbow" class="elbow"/>
        <geom name="forearm_visual" class="visual" fromto="0 0 0 0.25 0 0" size="0.03"
              material="sleeve"/>
        <geom name="forearm_collision" class="collision" fromto="0 0 0 0.25 0 0"
              size="0.03"/>
        <site name="elbow_site" pos="0 0 0"/>
        <body name="hand" pos="0.25 0 0">
          <inertial pos="0.05 0.01 0" mass="0.4" diaginertia="0.0002 0.0004 0.0005"/>
          <joint name="wrist" class="wrist"/>
          <geom name="palm_visual" class="visual" fromto="0 0 0 0.10 0 0" size="0.013"/>
          <geom name="palm_collision" class="collision" fromto="0 0 0 0.10 0 0"
                size="0.013"/>
          <site name="wrist" pos="0 0 0"/>
          <!-- Nominal grasp point of the relaxed hand; the planner uses the pads' midpoint. -->
          <site name="grasp" pos="0.17 0.03 0" rgba="0.2 0.9 0.2 1"/>
          <body name="index_1" pos="0.10 0 0">
            <inertial pos="0.02 0 0" mass="0.015" diaginertia="2e-6 2e-6 2e-6"/>
            <joint name="index_mcp" class="index_mcp"/>
            <geom name="index_1_visual" class="visual" fromto="0 0 0 0.04 0 0" size="0.009"/>
            <geom name="index_1_collision" class="collision" fromto="0 0 0 0.04 0 0"
                  size="0.009"/>
            <body name="index_2" pos="0.04 0 0">
              <inertial pos="0.02 0 0" mass="0.01" diaginertia="1.5e-6 1.5e-6 1.5e-6"/>
              <joint name="index_proximal" class="index_proximal"/>
              <geom name="index_2_visual" class="visual" fromto="0 0 0 0.04 0 0" size="0.008"/>
              <geom name="index_2_collision" class="collision" fromto="0 0 0 0.04 0 0"
                    size="0.008"/>
              <body name="index_3" pos="0.04 0 0">
                <inertial pos="0.02 0 0" mass="0.008" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="index_distal" class="index_distal"/>
                <geom name="index_3_visual" class="visual" fromto="0 0 0 0.033 0 0"
                      size="0.007"/>
                <geom name="index_3_collision" class="collision" fromto="0 0 0 0.033 0 0"
                      size="0.007"/>
                <geom name="index_pad_visual" class="visual_pad" pos="0.033 0.004 0"/>
                <site name="index_tip" pos="0.04 0 0"/>
                <site name="index_pad" pos="0.033 0.007 0"/>
              </body>
            </body>
          </body>
          <body name="thumb_1" pos="0 0 0">
            <inertial pos="0.045 0 0" mass="0.04" diaginertia="4e-6 3e-5 3e-5"/>
            <joint name="thumb_base" class="thumb_base"/>
            <geom name="thumb_1_visual" class="visual" fromto="0 0 0 0.09 0 0" size="0.011"/>
            <geom name="thumb_1_collision" class="collision" fromto="0 0 0 0.09 0 0"
                  size="0.011"/>
            <body name="thumb_2" pos="0.09 0 0">
              <inertial pos="0.03 0 0" mass="0.015" diaginertia="2e-6 5e-6 5e-6"/>
              <joint name="thumb_proximal" class="thumb_proximal"/>
              <geom name="thumb_2_visual" class="visual" fromto="0 0 0 0.06 0 0" size="0.009"/>
              <geom name="thumb_2_collision" class="collision" fromto="0 0 0 0.06 0 0"
                    size="0.009"/>
              <body name="thumb_3" pos="0.06 0 0">
                <inertial pos="0.02 0 0" mass="0.01" diaginertia="1e-6 1.5e-6 1.5e-6"/>
                <joint name="thumb_distal" class="thumb_distal"/>
                <geom name="thumb_3_visual" class="visual" fromto="0 0 0 0.032 0 0"
                      size="0.008"/>
                <geom name="thumb_3_collision" class="collision" fromto="0 0 0 0.032 0 0"
                      size="0.008"/>
                <geom name="thumb_pad_visual" class="visual_pad" pos="0.032 -0.005 0"/>
                <site name="thumb_tip" pos="0.04 0 0"/>
                <site name="thumb_pad" pos="0.032 -0.008 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- Adjacent links (MuJoCo also filters parent-child pairs; listed for clarity). -->
    <exclude name="shoulder_elbow" body1="upper_arm" body2="forearm"/>
    <exclude name="elbow_wrist" body1="forearm" body2="hand"/>
    <exclude name="palm_index" body1="hand" body2="index_1"/>
    <exclude name="index_mcp_proximal" body1="index_1" body2="index_2"/>
    <exclude name="index_proximal_distal" body1="index_2" body2="index_3"/>
    <exclude name="palm_thumb" body1="hand" body2="thumb_1"/>
    <exclude name="thumb_base_proximal" body1="thumb_1" body2="thumb_2"/>
    <exclude name="thumb_proximal_distal" body1="thumb_2" body2="thumb_3"/>
    <!-- The thumb metacarpal and the forearm share the wrist. -->
    <exclude name="forearm_thumb" body1="forearm" body2="thumb_1"/>
  </contact>

  <actuator>
    <position name="shoulder" joint="shoulder" class="shoulder"/>
    <position name="elbow" joint="elbow" class="elbow"/>
    <position name="wrist" joint="wrist" class="wrist"/>
    <position name="thumb_base" joint="thumb_base" class="thumb_base"/>
    <position name="index_mcp" joint="index_mcp" class="index_mcp"/>
    <position name="index_proximal" joint="index_proximal" class="index_proximal"/>
    <position name="index_distal" joint="index_distal" class="index_distal"/>
    <position name="thumb_proximal" joint="thumb_proximal" class="thumb_proximal"/>
    <position name="thumb_distal" joint="thumb_distal" class="thumb_distal"/>
  </actuator>
  <keyframe>
    <!-- The start posture of the article's experiment: the hand 20 cm in front of the body
         midline, fingers pointing medially (-x), palm towards the body.  qpos follows MuJoCo's
         joint order (shoulder, elbow, wrist, index x3, thumb x3); ctrl follows the actuators
         (Table 1 order).  Radians. -->
    <key name="home"
         qpos="1.20706917 2.26182906 -0.32730557 0.08726646 0.08726646 0.08726646 0.34906585 -0.08726646 -0.08726646"
         ctrl="1.20706917 2.26182906 -0.32730557 0.34906585 0.08726646 0.08726646 0.08726646 -0.08726646 -0.08726646"/>
  </keyframe>
</mujoco>
