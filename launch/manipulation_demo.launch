<launch>
  <!-- Moving the held rod (issue 18): a steel rod (E = 200 GPa, nu = 0.3, d = 2 mm, L = 0.5 m) held between a fixed
       base (rod_base, placed in `world` by a static transform) and a gripper that scripts/manipulation_demo.py moves
       in tf. helix_rod_node follows the gripper (~grip_frame rod_grip: the gripper's frame adapted by a static
       transform, whose x axis is the rod's tangent out of its end; the gripper's own z axis points along the rod).
       The script carries the rod from straight to the start pose (via a waypoint that picks its branch without a
       snap), previews the gripper turning in place to the goal (it snaps: the red rods and mark on ~preview show
       where), plans a motion that does not (~plan_tip_path: the green rods on ~planned_rods), and moves the gripper
       along the plan; the rod follows the gripper. rviz/manipulation.rviz shows it all.

       With rviz:=false nothing is drawn and the script runs once (loops:=1 is what scripts/run_manipulation_demo.sh
       passes headless) and exits with its status through scripts/roslaunch_until.py. -->
  <arg name="rviz" default="true"/>
  <arg name="loops" default="0" doc="runs to the goal: 0 forever (back and forth), else that many"/>
  <arg name="hold" default="2.0" doc="[s] pause after each stage"/>
  <arg name="rate" default="10.0" doc="[Hz] gripper steps a second"/>
  <arg name="start" default="[0.6, 0.3, 0.1]" doc="the start tip position [L], the base's orientation"/>
  <arg name="via" default="[0.8, -0.1, -0.2]" doc="the approach's waypoint from the straight rod to the start [L]"/>
  <arg name="via_steps" default="10" doc="straight steps from the straight rod to the waypoint"/>
  <arg name="start_steps" default="20" doc="straight steps from the waypoint to the start"/>
  <arg name="steps" default="40" doc="poses of the straight gripper motion previewed"/>
  <arg name="goal" default="[]" doc="the goal tip position [L]; empty: the start's"/>
  <arg name="goal_rotation" default="[0.0, 0.0, -1.5]"
       doc="rotation vector of the goal's tip frame [rad]: the default turn about z in 40 steps snaps at pose 7 (0.19 J)"/>
  <arg name="print" default="false" doc="print every gripper step"/>
  <arg name="stop_after" default="" doc="stay at this stage (start, preview, plan, following, goal); empty: run on"/>
  <arg name="follow_rate" default="50.0" doc="[Hz] the node's grip_frame lookups"/>
  <arg name="labels" default="false" doc="the node's label above the rod"/>
  <arg name="rviz_config" default="$(find helix_rod)/rviz/manipulation.rviz"/>

  <include file="$(find helix_rod)/launch/helix_rod.launch">
    <arg name="rviz" value="false"/>
    <arg name="youngs_modulus" value="2e11"/>
    <arg name="poisson_ratio" value="0.3"/>
    <arg name="diameter" value="0.002"/>
    <arg name="length" value="0.5"/>
    <arg name="density" value="7850.0"/>
    <arg name="grip_frame" value="rod_grip"/>
    <arg name="follow_rate" value="$(arg follow_rate)"/>
    <arg name="publish_labels" value="$(arg labels)"/>
  </include>

  <!-- world -> rod_base (the fixed base), gripper -> rod_grip (the README's adapter: x of rod_grip = z of the
       gripper, a turn of -pi/2 about y). -->
  <node pkg="helix_rod" type="static_frames.py" name="manipulation_frames">
    <rosparam param="transforms">
      - {parent: world, child: rod_base, xyz: [0.0, 0.0, 0.2], rpy: [0.0, 0.0, 0.0]}
      - {parent: gripper, child: rod_grip, xyz: [0.0, 0.0, 0.0], rpy: [0.0, -1.5707963267948966, 0.0]}
    </rosparam>
  </node>

  <node pkg="helix_rod" type="manipulation_demo.py" name="manipulation_demo" output="screen">
    <param name="node" value="helix_rod"/>
    <param name="loops" value="$(arg loops)"/>
    <param name="hold" value="$(arg hold)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="steps" value="$(arg steps)"/>
    <param name="via_steps" value="$(arg via_steps)"/>
    <param name="start_steps" value="$(arg start_steps)"/>
    <param name="print" value="$(arg print)"/>
    <param name="stop_after" value="$(arg stop_after)"/>
    <rosparam param="start" subst_value="true">$(arg start)</rosparam>
    <rosparam param="via" subst_value="true">$(arg via)</rosparam>
    <rosparam param="goal" subst_value="true">$(arg goal)</rosparam>
    <rosparam param="goal_rotation" subst_value="true">$(arg goal_rotation)</rosparam>
    <rosparam param="adapter_rpy">[0.0, -1.5707963267948966, 0.0]</rosparam>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(arg rviz_config)"/>
</launch>
