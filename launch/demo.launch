<launch>
  <!-- Load sweep in the manner of the paper's Fig. 4: the paper's Table 1 rod (E = 3.89 GPa, nu = 0.25,
       d = 5 mm, L = 40 mm); the force on the tip rises along +z while the torque about the tip stays fixed.
       The rod follows the compression branch by continuation: its radius shrinks, the magnitude of its
       helix angle grows, and its limit is the straight rod. The defaults scale the paper's 47.5 N from
       1/10 to 10x with a 6 N m torque so the 40 mm rod visibly bends (the paper's own 9.5e-3 N m torque
       bends it by less than 0.2 mm; see README and docs/). -->
  <arg name="rviz" default="true"/>
  <arg name="loops" default="0" doc="sweeps to play; 0: forever"/>
  <arg name="steps" default="80"/>
  <arg name="rate" default="10.0" doc="loads per second [Hz]"/>
  <arg name="force_start" default="4.75" doc="[N]"/>
  <arg name="force_end" default="475.0" doc="[N]"/>
  <arg name="torque" default="[6.0, 0.0, 0.0]" doc="[N m], about the tip point"/>
  <arg name="print" default="true" doc="print each solved configuration"/>
  <arg name="bounce" default="false" doc="alternate the sweep direction each loop"/>

  <include file="$(find helix_rod)/launch/helix_rod.launch">
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="initial_force" value="[0.0, 0.0, $(arg force_start)]"/>
    <arg name="initial_torque" value="$(arg torque)"/>
  </include>

  <node pkg="helix_rod" type="load_sweep.py" name="load_sweep" output="screen" required="true">
    <remap from="wrench" to="helix_rod/wrench"/>
    <remap from="configuration" to="helix_rod/configuration"/>
    <param name="force_start" value="$(arg force_start)"/>
    <param name="force_end" value="$(arg force_end)"/>
    <rosparam param="torque" subst_value="true">$(arg torque)</rosparam>
    <param name="steps" value="$(arg steps)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="loops" value="$(arg loops)"/>
    <param name="print" value="$(arg print)"/>
    <param name="bounce" value="$(arg bounce)"/>
  </node>
</launch>
