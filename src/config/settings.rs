//! Everything a plant run is configured by, as plain values.

use crate::physics::{AbsorberKind, HalfCarParams};
use crate::validation::{ParamError, Range};
use crate::road::iso8608::{self, OuSpec};
use crate::road::RoadSpec;

/// Where the road comes from (`road.source`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoadSource {
    /// Generated ISO 8608 random road (model section 4).
    Iso8608,
    /// Generated harmonic road.
    Harmonic,
    /// Samples received on the `road` topic.
    Topic,
    /// Samples replayed from `road.file` (CSV or MCAP recording).
    File,
}

crate::named_choice!(RoadSource, "road source", {
    Iso8608 => "iso8608" | "iso",
    Harmonic => "harmonic",
    Topic => "topic",
    File => "file",
});

/// Road settings (`road.*`).
#[derive(Clone, Debug, PartialEq)]
pub struct RoadSettings {
    pub source: RoadSource,
    pub gq_n0: f64,
    pub n_min: f64,
    pub seed: i64,
    pub amplitude: f64,
    pub frequency: f64,
    pub file: String,
}

/// What an input from outside may be (`road.max_*`, `actuator.max_force`): a sample outside
/// these is refused (a force beyond its limit is saturated), counted and logged, never
/// integrated as it came.
#[derive(Clone, Debug, PartialEq)]
pub struct InputLimits {
    /// Largest road height from equilibrium, m.
    pub max_road_height: f64,
    /// Largest road slope between consecutive samples, |dz| / (v dt), -.
    pub max_road_slope: f64,
    /// How far ahead of the plant's time a road sample may be stamped, s.
    pub max_lead_s: f64,
    /// How far behind the plant's time a road sample may be stamped, s.
    pub max_age_s: f64,
    /// Largest actuator force per axle, N (larger commands are saturated).
    pub max_actuator_force: f64,
}

/// Which files a remote participant may make the node read (`files.*`).
#[derive(Clone, Debug, PartialEq)]
pub struct FileSettings {
    /// Folders (colon separated) under which `road.file` may name a file; empty entries are
    /// left out. Default: the node's working folder and its `recordings/`.
    pub roots: String,
    /// Largest file read, bytes.
    pub max_bytes: i64,
    /// Longest a road file may take to load, s.
    pub load_timeout_s: f64,
}

/// Opt-in real-time scheduling of the loop (`rt.*`), fixed at start.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RtSettings {
    /// SCHED_FIFO priority of the loop thread, 1-99; 0: the default scheduler.
    pub priority: i64,
    /// Lock every page of the process in memory (mlockall), so the loop never waits on a page
    /// fault.
    pub lock_memory: bool,
}

/// The full configuration of a plant: physics, road and the loop around them.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantSettings {
    pub params: HalfCarParams,
    /// Vehicle speed, m/s.
    pub speed: f64,
    pub road: RoadSettings,
    /// Integration rate, Hz (step `1/rate_hz`).
    pub rate_hz: f64,
    /// Rate of `metrics` and `state`, Hz (at most `rate_hz`).
    pub publish_rate_hz: f64,
    /// Sliding RMS window of the metrics, s.
    pub rms_window_s: f64,
    /// Run on simulated time and publish `/clock` instead of following the wall clock.
    pub sim_time: bool,
    /// In sim time: simulated seconds per wall second; 0 runs as fast as possible.
    pub real_time_factor: f64,
    /// Stop after this much simulated time, s (0: run until stopped).
    pub stop_after_s: f64,
    /// Actuator force falls back to zero when no command arrived for this long, s.
    pub actuator_timeout_s: f64,
    /// Period of the one-line status on stderr, s (0: off).
    pub status_period_s: f64,
    pub record_enabled: bool,
    /// Recording file; empty: a timestamped file under `recordings/`.
    pub record_path: String,
    /// Split the recording into parts of at most this long (wall time), s (0: one file).
    pub record_max_duration_s: f64,
    /// Split the recording into parts of at most about this size, bytes (0: one file).
    pub record_max_bytes: i64,
    pub limits: InputLimits,
    pub files: FileSettings,
    /// Free running or in lockstep with a controller (`sync.*`).
    pub sync: super::sync::SyncSettings,
    /// Run as a managed (lifecycle) node.
    pub lifecycle: bool,
    pub rt: RtSettings,
    /// The standard interfaces: tf frame prefix and which ones are published.
    pub standard: StandardSettings,
    /// How long a lossless write waits for a reader that does not take its samples.
    pub blocked_reader: BlockedReaderSettings,
}

/// What a blocked writer does once `timeout_s` has passed (`blocked_reader.on_timeout`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnBlockedReader {
    /// The writer gives that sample up and writes on without waiting (each sample the topic's
    /// readers then miss is counted) until its readers take samples again.
    Continue,
    /// The node stops with an error (its recording closed).
    Stop,
}

crate::named_choice!(OnBlockedReader, "blocked_reader.on_timeout", { Continue => "continue", Stop => "stop" });

/// A lossless write (lockstep, sim time as fast as possible) waits while a reliable reader's
/// window is full; a reader that stopped reading (a stopped process, a stalled callback) would
/// hold the plant for ever. After `timeout_s` the writer does what `on_timeout` says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockedReaderSettings {
    pub timeout_s: f64,
    pub on_timeout: OnBlockedReader,
}

impl Default for BlockedReaderSettings {
    fn default() -> Self {
        BlockedReaderSettings { timeout_s: 5.0, on_timeout: OnBlockedReader::Continue }
    }
}

/// The standard interfaces (`interface::standard`, docs/ros_node.md "Standard interfaces").
#[derive(Clone, Debug, PartialEq)]
pub struct StandardSettings {
    /// Prefix of every tf frame name (`car1/` gives `car1/base_link`); empty: the namespace's.
    pub frame_prefix: String,
    pub tf: bool,
    pub imu: bool,
    pub joint_states: bool,
    pub robot_description: bool,
    /// Serve ros2_control's topic-based hardware interface: joint states on
    /// `/robot_joint_states`, effort commands from `/robot_joint_commands`.
    pub ros2_control: bool,
}

impl Default for StandardSettings {
    fn default() -> Self {
        StandardSettings { frame_prefix: String::new(), tf: true, imu: true, joint_states: true, robot_description: true, ros2_control: false }
    }
}

/// Longest `frame_prefix`, characters.
pub const FRAME_PREFIX_MAX: usize = 256;

impl StandardSettings {
    /// A frame prefix tf2 takes: names of letters, digits, `_`, `-`, `.`, each ended by `/`
    /// (`car1/`: a prefix is glued to the frame name, and `car1base_link` was never meant), none
    /// empty, `.` or `..`, not starting with `/` (tf2 refuses frame ids that do).
    pub fn check_frame_prefix(&self) -> Result<(), String> {
        let p = &self.frame_prefix;
        if p.is_empty() {
            return Ok(());
        }
        let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '/');
        let names_ok = p.trim_end_matches('/').split('/').all(|n| !n.is_empty() && n != "." && n != "..");
        if p.chars().count() > FRAME_PREFIX_MAX || !p.ends_with('/') || !names_ok || !p.chars().all(allowed) {
            // Shown escaped: the value may hold anything (control characters, a megabyte).
            let shown: String = p.chars().take(80).flat_map(char::escape_debug).collect();
            return Err(format!(
                "frame_prefix '{shown}' is not allowed: names of letters, digits, '_', '-' and '.' (not . or ..), each followed by '/', at most {FRAME_PREFIX_MAX} characters, e.g. car1/ or fleet/car1/"
            ));
        }
        Ok(())
    }
}

impl Default for PlantSettings {
    fn default() -> Self {
        PlantSettings {
            params: HalfCarParams::defaults(AbsorberKind::Ides),
            speed: 15.0,
            road: RoadSettings {
                source: RoadSource::Iso8608,
                gq_n0: iso8608::STUDY_GQ_N0,
                n_min: 0.011,
                seed: 1,
                amplitude: 0.04,
                frequency: 1.5,
                file: String::new(),
            },
            rate_hz: 1000.0,
            publish_rate_hz: 100.0,
            rms_window_s: 5.0,
            sim_time: false,
            real_time_factor: 1.0,
            stop_after_s: 0.0,
            // 2.5 periods of a 10 Hz command stream: its jitter (gaps of 0.1018 s were seen)
            // does not drop the force between commands.
            actuator_timeout_s: 0.25,
            status_period_s: 5.0,
            record_enabled: true,
            record_path: String::new(),
            record_max_duration_s: 0.0,
            record_max_bytes: 0,
            limits: InputLimits { max_road_height: 1.0, max_road_slope: 100.0, max_lead_s: 1.0, max_age_s: 1.0, max_actuator_force: 10_000.0 },
            files: FileSettings { roots: ".:recordings".into(), max_bytes: 1 << 30, load_timeout_s: 10.0 },
            sync: Default::default(),
            lifecycle: false,
            rt: RtSettings::default(),
            standard: StandardSettings::default(),
            blocked_reader: BlockedReaderSettings::default(),
        }
    }
}

pub mod limits {
    use super::Range;
    pub const RATE_HZ: Range = Range::new(10.0, 20_000.0, "Hz");
    pub const PUBLISH_RATE_HZ: Range = Range::new(0.1, 20_000.0, "Hz");
    pub const RMS_WINDOW_S: Range = Range::new(0.01, 3600.0, "s");
    pub const REAL_TIME_FACTOR: Range = Range::new(0.0, 1e6, "");
    pub const STOP_AFTER_S: Range = Range::new(0.0, 1e9, "s");
    pub const ACTUATOR_TIMEOUT_S: Range = Range::new(0.0, 3600.0, "s");
    pub const STATUS_PERIOD_S: Range = Range::new(0.0, 3600.0, "s");
    pub const AMPLITUDE: Range = Range::new(0.0, 1.0, "m");
    pub const FREQUENCY: Range = Range::new(0.0, 200.0, "Hz");
    pub const SEED: Range = Range::new(0.0, 9.007_199_254_740_992e15, "");
    pub const MAX_ROAD_HEIGHT: Range = Range::new(0.001, 100.0, "m");
    pub const MAX_ROAD_SLOPE: Range = Range::new(0.01, 1000.0, "");
    pub const MAX_LEAD_S: Range = Range::new(0.0, 3600.0, "s");
    pub const MAX_AGE_S: Range = Range::new(0.001, 3600.0, "s");
    pub const MAX_ACTUATOR_FORCE: Range = Range::new(1.0, 1e7, "N");
    pub const FILE_MAX_BYTES: Range = Range::new(1024.0, 68_719_476_736.0, "bytes");
    pub const LOAD_TIMEOUT_S: Range = Range::new(0.1, 600.0, "s");
    /// Parts of a split recording: 0 (one file), or at least the lower bound.
    pub const RECORD_MAX_DURATION_S: Range = Range::new(1.0, 1e7, "s");
    pub const RECORD_MAX_BYTES: Range = Range::new(1_048_576.0, 1_099_511_627_776.0, "bytes");
    /// SCHED_FIFO priorities on Linux (0: off).
    pub const RT_PRIORITY: Range = Range::new(0.0, 99.0, "");
    /// Longer than a report (0.5 s) and the heartbeat period of common DDS readers.
    pub const BLOCKED_READER_TIMEOUT_S: Range = Range::new(0.2, 3600.0, "s");
}

impl PlantSettings {
    /// Validate everything; the first offending parameter is named.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.params.validate()?;
        self.ou_spec().validate()?;
        limits::AMPLITUDE.check("road.amplitude", self.road.amplitude)?;
        limits::FREQUENCY.check("road.frequency", self.road.frequency)?;
        limits::SEED.check("road.seed", self.road.seed as f64)?;
        limits::RATE_HZ.check("rate_hz", self.rate_hz)?;
        limits::PUBLISH_RATE_HZ.check("publish_rate_hz", self.publish_rate_hz)?;
        if self.publish_rate_hz > self.rate_hz {
            return Err(ParamError::new(
                "publish_rate_hz",
                self.publish_rate_hz,
                format!("at most rate_hz = {} Hz", self.rate_hz),
            ));
        }
        limits::RMS_WINDOW_S.check("rms_window_s", self.rms_window_s)?;
        limits::REAL_TIME_FACTOR.check("real_time_factor", self.real_time_factor)?;
        limits::STOP_AFTER_S.check("stop_after_s", self.stop_after_s)?;
        limits::ACTUATOR_TIMEOUT_S.check("actuator_timeout_s", self.actuator_timeout_s)?;
        limits::STATUS_PERIOD_S.check("status_period_s", self.status_period_s)?;
        let l = &self.limits;
        limits::MAX_ROAD_HEIGHT.check("road.max_height", l.max_road_height)?;
        limits::MAX_ROAD_SLOPE.check("road.max_slope", l.max_road_slope)?;
        limits::MAX_LEAD_S.check("road.max_lead_s", l.max_lead_s)?;
        limits::MAX_AGE_S.check("road.max_age_s", l.max_age_s)?;
        limits::MAX_ACTUATOR_FORCE.check("actuator.max_force", l.max_actuator_force)?;
        limits::FILE_MAX_BYTES.check("files.max_bytes", self.files.max_bytes as f64)?;
        limits::LOAD_TIMEOUT_S.check("files.load_timeout_s", self.files.load_timeout_s)?;
        limits::RECORD_MAX_DURATION_S.check_or_zero("record.max_duration_s", self.record_max_duration_s)?;
        limits::RECORD_MAX_BYTES.check_or_zero("record.max_bytes", self.record_max_bytes as f64)?;
        self.sync.validate(self.rate_hz)?;
        limits::RT_PRIORITY.check("rt.priority", self.rt.priority as f64)?;
        limits::BLOCKED_READER_TIMEOUT_S.check("blocked_reader.timeout_s", self.blocked_reader.timeout_s)?;
        Ok(())
    }

    pub fn ou_spec(&self) -> OuSpec {
        OuSpec { gq_n0: self.road.gq_n0, n0: 0.1, n_min: self.road.n_min, speed: self.speed }
    }

    /// Integration step, s.
    pub fn dt(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// The road spec for the generated sources; `None` for topic and file, whose samples come
    /// from outside.
    pub fn generated_road(&self) -> Option<RoadSpec> {
        match self.road.source {
            RoadSource::Iso8608 => Some(RoadSpec::Iso { gq_n0: self.road.gq_n0, n_min: self.road.n_min }),
            RoadSource::Harmonic => {
                Some(RoadSpec::Harmonic { amplitude: self.road.amplitude, frequency: self.road.frequency })
            }
            RoadSource::Topic | RoadSource::File => None,
        }
    }

    /// Road seed as the generator takes it.
    pub fn seed(&self) -> u64 {
        self.road.seed as u64
    }
}
