<launch>
  <!-- helix_rod_node with config/default.yaml (the paper's Table 1 rod), an optional user overlay and rviz.
       Every parameter argument left empty keeps the YAML value. -->
  <arg name="rviz" default="true" doc="start rviz with rviz/helix_rod.rviz"/>
  <arg name="config" default="$(find helix_rod)/config/default.yaml" doc="parameter file"/>
  <arg name="user_config" default="" doc="optional YAML overlaid on config"/>
  <arg name="node_name" default="helix_rod"/>
  <arg name="output" default="screen"/>
  <arg name="youngs_modulus" default="" doc="E [Pa], (0, 1e15]"/>
  <arg name="poisson_ratio" default="" doc="nu, (-1, 0.5]"/>
  <arg name="diameter" default="" doc="d [m], [1e-12, 10]"/>
  <arg name="length" default="" doc="L [m], (0, 1e6]"/>
  <arg name="base_frame" default=""/>
  <arg name="tip_frame" default=""/>
  <arg name="axis_frame" default=""/>
  <arg name="samples" default="" doc="centerline samples, [2, 100000]"/>
  <arg name="tube_sides" default="" doc="[3, 256]"/>
  <arg name="adaptive_sampling" default="" doc="true|false: sample count from chord_tolerance"/>
  <arg name="chord_tolerance" default="" doc="fraction of the diameter, (0, 100]"/>
  <arg name="max_tube_vertices" default="" doc="[18, 1e7]"/>
  <arg name="publish_tube" default="" doc="true|false"/>
  <arg name="publish_centerline" default="" doc="true|false"/>
  <arg name="publish_tf" default="" doc="true|false"/>
  <arg name="publish_labels" default="" doc="true|false"/>
  <arg name="change_tolerance" default="" doc="[m], 0: off"/>
  <arg name="display_rate" default="" doc="[Hz] most Path and marker messages a second, [0, 1000], 0: every load"/>
  <arg name="lod_pixels" default="" doc="level of detail: on-screen size of the rod [px], [0, 100000], 0: off"/>
  <arg name="initial_force" default="" doc="optional initial load [N], e.g. '[0, 0, 10]'"/>
  <arg name="initial_torque" default="" doc="optional initial torque about the tip [N m], e.g. '[1, 0, 0]'"/>
  <arg name="grip_frame" default="" doc="a gripper's tf frame the held tip follows (empty: the YAML's, off)"/>
  <arg name="follow_rate" default="" doc="[Hz] grip_frame lookups a second, (0, 1000]"/>
  <arg name="density" default="" doc="[kg/m^3] for the gravity estimate, [0, 1e6], 0: not given"/>
  <arg name="search_budget" default="" doc="the clamped search's budget, a multiple of the default, [0.25, 16]"/>

  <node pkg="helix_rod" type="helix_rod_node" name="$(arg node_name)" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval user_config != '')" command="load" file="$(arg user_config)"/>
    <param if="$(eval youngs_modulus != '')" name="youngs_modulus" value="$(arg youngs_modulus)" type="double"/>
    <param if="$(eval poisson_ratio != '')" name="poisson_ratio" value="$(arg poisson_ratio)" type="double"/>
    <param if="$(eval diameter != '')" name="diameter" value="$(arg diameter)" type="double"/>
    <param if="$(eval length != '')" name="length" value="$(arg length)" type="double"/>
    <param if="$(eval base_frame != '')" name="base_frame" value="$(arg base_frame)" type="str"/>
    <param if="$(eval tip_frame != '')" name="tip_frame" value="$(arg tip_frame)" type="str"/>
    <param if="$(eval axis_frame != '')" name="axis_frame" value="$(arg axis_frame)" type="str"/>
    <param if="$(eval samples != '')" name="samples" value="$(arg samples)" type="int"/>
    <param if="$(eval tube_sides != '')" name="tube_sides" value="$(arg tube_sides)" type="int"/>
    <param if="$(eval adaptive_sampling != '')" name="adaptive_sampling" value="$(arg adaptive_sampling)" type="bool"/>
    <param if="$(eval chord_tolerance != '')" name="chord_tolerance" value="$(arg chord_tolerance)" type="double"/>
    <param if="$(eval max_tube_vertices != '')" name="max_tube_vertices" value="$(arg max_tube_vertices)" type="int"/>
    <param if="$(eval publish_tube != '')" name="publish_tube" value="$(arg publish_tube)" type="bool"/>
    <param if="$(eval publish_centerline != '')" name="publish_centerline" value="$(arg publish_centerline)" type="bool"/>
    <param if="$(eval publish_tf != '')" name="publish_tf" value="$(arg publish_tf)" type="bool"/>
    <param if="$(eval publish_labels != '')" name="publish_labels" value="$(arg publish_labels)" type="bool"/>
    <param if="$(eval change_tolerance != '')" name="change_tolerance" value="$(arg change_tolerance)" type="double"/>
    <param if="$(eval display_rate != '')" name="display_rate" value="$(arg display_rate)" type="double"/>
    <param if="$(eval lod_pixels != '')" name="lod_pixels" value="$(arg lod_pixels)" type="double"/>
    <rosparam if="$(eval initial_force != '')" param="initial_force" subst_value="true">$(arg initial_force)</rosparam>
    <rosparam if="$(eval initial_torque != '')" param="initial_torque" subst_value="true">$(arg initial_torque)</rosparam>
    <param if="$(eval grip_frame != '')" name="grip_frame" value="$(arg grip_frame)" type="str"/>
    <param if="$(eval follow_rate != '')" name="follow_rate" value="$(arg follow_rate)" type="double"/>
    <param if="$(eval density != '')" name="density" value="$(arg density)" type="double"/>
    <param if="$(eval search_budget != '')" name="search_budget" value="$(arg search_budget)" type="double"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find helix_rod)/rviz/helix_rod.rviz"/>
</launch>
