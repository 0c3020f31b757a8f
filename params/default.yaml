# Every parameter of half_car_node at its embedded default (the node runs the same without
# this file). Load with: half_car_node --ros-args --params-file params/default.yaml
# or offline:           half_car simulate --params params/default.yaml
# Names, units and ranges: docs/ros_node.md (checked against config::PARAMS by a test).
/**:
  ros__parameters:
    absorber: ides            # original | ines | ides
    front:
      b: 200.0                # absorber inertance [kg]
      kb: 1000.0              # IDES linear absorber spring [N/m]
      cb: 1000000.0           # IDES D^2-modulated damper [N s/m^3]
      k: 18000.0              # suspension stiffness [N/m] (read-only at run time)
      c: 1000.0               # suspension damping [N s/m] (read-only)
      kt: 200000.0            # tire stiffness [N/m] (read-only)
      mu: 40.0                # unsprung mass [kg] (read-only)
    rear:
      b: 200.0
      kb: 1000.0
      cb: 1000000.0
      k: 22000.0
      c: 1000.0
      kt: 200000.0
      mu: 45.0
    tyre:
      contact: linear         # linear (the study's) | unilateral (no load once lifted)
    vehicle:                  # all read-only at run time
      ms: 690.0               # sprung mass [kg]
      i_phi: 1222.0           # pitch inertia [kg m^2]
      lf: 1.3                 # CoM to front axle [m]
      lr: 1.5                 # CoM to rear axle [m]
      g: 9.81                 # [m/s^2]
    speed: 15.0               # [m/s]
    road:
      source: iso8608         # iso8608 | harmonic | topic | file
      gq_n0: 6.4e-05          # ISO 8608 Gq(n0) [m^3] (the study's road)
      n_min: 0.011            # [1/m]
      seed: 1
      amplitude: 0.04         # harmonic road [m]
      frequency: 1.5          # harmonic road [Hz]
      file: ''                # CSV (t, zf[, zr]) or recording, for road.source file
      max_height: 1.0         # road samples higher than this are refused [m]
      max_slope: 100.0        # steeper from the previous sample: refused [-]
      max_lead_s: 1.0         # stamped further ahead of the plant: refused [s]
      max_age_s: 1.0          # stamped further behind: refused [s]
    rate_hz: 1000.0           # integration rate [Hz]
    publish_rate_hz: 100.0    # metrics/state rate [Hz]
    rms_window_s: 5.0         # sliding RMS window [s]
    use_sim_time: false       # true: sim time, publish /clock (read-only)
    real_time_factor: 1.0     # sim time pacing; 0 = as fast as possible
    stop_after_s: 0.0         # 0 = run until stopped (read-only)
    actuator_timeout_s: 0.25  # [s]; 0 = hold the last command; suits >= 10 Hz command streams
    actuator:
      max_force: 10000.0      # larger commands are saturated [N]
    files:                    # what road.file may name (read-only)
      roots: '.:recordings'   # colon-separated folders
      max_bytes: 1073741824   # [bytes]
      load_timeout_s: 10.0    # [s]
    rt:                       # opt-in real-time loop (read-only)
      priority: 0             # SCHED_FIFO priority of the loop thread, 1-99; 0 = off
      lock_memory: false      # mlockall the node's memory
    status_period_s: 5.0      # one-line status on stderr and /rosout [s]; 0 = off
    sync:
      mode: free              # free | lockstep (controller in the loop; read-only)
      period_s: 0.001         # lockstep control period [s], whole steps (read-only)
      inputs: actuator        # what a lockstep period waits for: actuator, road, actuator,road (read-only)
      timeout_s: 1.0          # lockstep: wall time before a missing input is reported [s]
    lifecycle: false          # managed (lifecycle) node: starts unconfigured (read-only)
    frame_prefix: ''          # tf frame prefix, e.g. car1/; '' = the namespace's (read-only)
    publish:                  # the standard interfaces (read-only)
      tf: true                # /tf, /tf_static
      imu: true               # ~/imu (sensor_msgs/Imu)
      joint_states: true      # ~/joint_states (sensor_msgs/JointState)
      robot_description: true # robot_description (URDF)
    ros2_control: false       # ros2_control topic-based interface: /robot_joint_states, /robot_joint_commands (read-only)
    blocked_reader:           # a lossless write and a reader that does not take its samples (read-only)
      timeout_s: 5.0          # longest wait [s]; reported after 0.5 s
      on_timeout: continue    # continue (go on, count what it misses) | stop (exit 1)
    record:
      enabled: true           # read-only
      path: ''                # read-only
      max_duration_s: 0.0     # parts of at most this long [s], 0 = one file (read-only)
      max_bytes: 0            # parts of at most about this size [bytes], 0 = one file (read-only)
