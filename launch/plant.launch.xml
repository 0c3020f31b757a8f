<!-- One half-car plant (half_car_node): plant.launch.py in XML, the same arguments, the same
     node with the same parameters (a test compares them).
       ros2 launch half_car plant.launch.xml absorber:=ines speed:=25.0 namespace:=car1
     An argument left empty keeps the node's own default, or the value params_file gives it:
     the file is applied first, then each argument given (as global parameters, a /** section). -->
<launch>
  <arg name="namespace" default="" description="Namespace of the plant, e.g. car1: its topics become /car1/half_car/... (empty: the root)"/>
  <arg name="node_name" default="half_car" description="Name of the node"/>
  <arg name="params_file" default="" description="ROS 2 parameter YAML applied before the arguments, e.g. the installed share/half_car/params/ines.yaml (relative: to the folder ros2 launch runs in; empty: none)"/>
  <arg name="absorber" default="" description="original | ines | ides (empty: the node's default, or params_file's value)"/>
  <arg name="speed" default="" description="Vehicle speed, m/s: a double, with its decimal point (25.0) (empty: the node's default, or params_file's value)"/>
  <arg name="road_source" default="" description="iso8608 | harmonic | topic | file (empty: the node's default, or params_file's value)"/>
  <arg name="road_seed" default="" description="Seed of the random road (an integer) (empty: the node's default, or params_file's value)"/>
  <arg name="road_file" default="" description="Road file replayed when road_source is file (CSV or MCAP of this node) (empty: the node's default, or params_file's value)"/>
  <arg name="use_sim_time" default="" description="true: run on simulated time and publish it on /clock (empty: the node's default, or params_file's value)"/>
  <arg name="real_time_factor" default="" description="In sim time: simulated s per wall s; 0.0 as fast as possible (empty: the node's default, or params_file's value)"/>
  <arg name="record" default="" description="true | false: record every topic to MCAP (empty: the node's default, or params_file's value)"/>
  <arg name="record_path" default="" description="MCAP file to record to (relative: to the folder ros2 launch runs in); the node's default is recordings/&lt;namespace&gt;_&lt;node&gt;_&lt;UTC&gt;_&lt;pid&gt;.mcap there (empty: the node's default, or params_file's value)"/>
  <arg name="stop_after_s" default="" description="Stop after this much simulated time, s (a double: 60.0) (empty: the node's default, or params_file's value)"/>
  <arg name="lockstep" default="false" description="true: sync.mode lockstep, a controller in the loop: the plant waits for its force every control period (implies use_sim_time)">
    <choice value="true"/>
    <choice value="false"/>
  </arg>
  <group>
    <!-- "given": '-value' differs from '-' (launch_xml's not-equals does not take an empty '' as
         the empty string: it is always unequal to it). -->
    <set_parameters_from_file filename="$(var params_file)" if="$(not-equals '-$(var params_file)' '-')"/>
    <set_parameter name="absorber" value="$(var absorber)" if="$(not-equals '-$(var absorber)' '-')"/>
    <set_parameter name="speed" value="$(var speed)" if="$(not-equals '-$(var speed)' '-')"/>
    <set_parameter name="road.source" value="$(var road_source)" if="$(not-equals '-$(var road_source)' '-')"/>
    <set_parameter name="road.seed" value="$(var road_seed)" if="$(not-equals '-$(var road_seed)' '-')"/>
    <set_parameter name="road.file" value="$(var road_file)" if="$(not-equals '-$(var road_file)' '-')"/>
    <set_parameter name="use_sim_time" value="$(var use_sim_time)" if="$(not-equals '-$(var use_sim_time)' '-')"/>
    <set_parameter name="real_time_factor" value="$(var real_time_factor)" if="$(not-equals '-$(var real_time_factor)' '-')"/>
    <set_parameter name="record.enabled" value="$(var record)" if="$(not-equals '-$(var record)' '-')"/>
    <set_parameter name="record.path" value="$(var record_path)" if="$(not-equals '-$(var record_path)' '-')"/>
    <set_parameter name="stop_after_s" value="$(var stop_after_s)" if="$(not-equals '-$(var stop_after_s)' '-')"/>
    <set_parameter name="sync.mode" value="lockstep" if="$(var lockstep)"/>
    <node pkg="half_car" exec="half_car_node" name="$(var node_name)" namespace="$(var namespace)" output="screen"/>
  </group>
</launch>
