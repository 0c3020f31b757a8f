//! Health of the plant loop: tick period and lateness statistics, overruns, rejected inputs and
//! faults, as `diagnostic_msgs/DiagnosticArray` on `/diagnostics` and as the exit summary.

use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue};
use ros2_interfaces_jazzy_serde::std_msgs::msg::Header;

/// Lateness histogram with 1 us bins up to 100 ms (overflow in the last bin): percentiles over
/// a whole run without keeping every sample.
#[derive(Clone, Debug)]
pub struct Histogram {
    bins: Vec<u64>,
    count: u64,
    max_ns: u64,
}

const BIN_NS: u64 = 1_000;
const N_BINS: usize = 100_000;

impl Default for Histogram {
    fn default() -> Self {
        Histogram { bins: vec![0; N_BINS + 1], count: 0, max_ns: 0 }
    }
}

impl Histogram {
    pub fn push(&mut self, ns: u64) {
        self.bins[((ns / BIN_NS) as usize).min(N_BINS)] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    pub fn max_s(&self) -> f64 {
        self.max_ns as f64 / 1e9
    }

    /// Upper edge of the bin holding the q-quantile, s (resolution 1 us).
    pub fn quantile_s(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let rank = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0;
        for (i, n) in self.bins.iter().enumerate() {
            seen += n;
            if seen >= rank {
                // Divided, not multiplied by 1e-9: 552 us prints as 0.000552, not ...0001.
                return ((i as u64 + 1) * BIN_NS) as f64 / 1e9;
            }
        }
        self.max_s()
    }

    /// Fraction of samples above `s` seconds (bin resolution).
    pub fn fraction_above(&self, s: f64) -> f64 {
        let from = ((s * 1e9) as u64 / BIN_NS) as usize;
        let n: u64 = self.bins[from.min(N_BINS)..].iter().sum();
        n as f64 / self.count.max(1) as f64
    }
}

/// Counters of the loop, cumulative since start.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    /// Wake-ups of the loop.
    pub ticks: u64,
    /// Deadlines that passed while a previous tick was still late (their steps were integrated
    /// by the late tick).
    pub overruns: u64,
    /// Steps run before their deadline because an input arrived (at most one step ahead).
    pub early_steps: u64,
    /// Inputs refused or changed, by kind.
    pub refusals: super::refusals::Refusals,
    pub integration_faults: u64,
    /// Times the plant was reset to rest after it could not be integrated (see `faults`).
    pub plant_resets: u64,
    /// Steps skipped instead of integrated in one burst after the loop fell far behind.
    pub skipped_steps: u64,
    pub publish_errors: u64,
    pub sink_dropped: u64,
    /// Why the recorder stopped (empty while it records or when there is none).
    pub sink_error: String,
    pub last_fault: String,
    /// End of the `file` road once the plant has passed it (its last heights are held).
    pub road_file_ended_at_s: Option<f64>,
    /// Samples not sent because their writer gave up on a reader that does not take them
    /// (`blocked_reader.on_timeout` continue).
    pub blocked_reader_missed: u64,
    /// Topics whose writer has given up on a blocked reader now.
    pub blocked_topics: Vec<String>,
    /// Why the loop must end (`blocked_reader.on_timeout` stop).
    pub fatal: Option<String>,
}

/// Statistics of the last diagnostics window (one second of wall time).
#[derive(Clone, Debug, Default)]
pub struct Window {
    lateness_ns: Vec<u64>,
    period_ns: Vec<u64>,
}

impl Window {
    pub fn push(&mut self, lateness_ns: u64, period_ns: Option<u64>) {
        self.lateness_ns.push(lateness_ns);
        if let Some(p) = period_ns {
            self.period_ns.push(p);
        }
    }

    pub fn clear(&mut self) {
        self.lateness_ns.clear();
        self.period_ns.clear();
    }
}

fn pct(sorted: &[u64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i] as f64 * 1e-9
}

/// What happened during one diagnostics window (differences of the counters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WindowCounts {
    pub overruns: u64,
    /// Inputs refused (or saturated).
    pub rejected: u64,
    pub faults: u64,
    pub resets: u64,
    /// Messages the recorder could not take.
    pub dropped: u64,
    /// Samples not sent to blocked readers.
    pub blocked_missed: u64,
}

impl WindowCounts {
    /// The counts of `now` beyond those of `before` (a copy taken at the window's start).
    pub fn between(before: &Counters, now: &Counters) -> WindowCounts {
        WindowCounts {
            overruns: now.overruns - before.overruns,
            rejected: now.refusals.all() - before.refusals.all(),
            faults: now.integration_faults - before.integration_faults,
            resets: now.plant_resets - before.plant_resets,
            dropped: now.sink_dropped.saturating_sub(before.sink_dropped),
            blocked_missed: now.blocked_reader_missed - before.blocked_reader_missed,
        }
    }
}

/// What one /diagnostics message reports besides the counters.
pub struct Snapshot<'a> {
    pub hardware_id: &'a str,
    pub name: &'a str,
    pub mode: &'a str,
    pub sim_time: f64,
    pub rate_hz: f64,
    /// Simulated minus elapsed wall time (wall-clock and paced sim-time modes), s.
    pub drift_s: Option<f64>,
    pub real_time_factor: f64,
    pub counters: &'a Counters,
    /// More key-values (run state, lockstep), and a warning that makes an otherwise healthy
    /// window WARN (a stalled lockstep period).
    pub extra: (Vec<(&'static str, String)>, Option<String>),
}

/// Overruns a window may have and still be OK, as a fraction of its deadlines (ticks and
/// overruns): an ordinary shared machine overruns now and then, and a level that is WARN
/// nearly always says nothing. More than this is WARN; every overrun is in the values.
pub const OVERRUN_TOLERANCE: f64 = 0.05;

/// The DiagnosticArray of one window. Level: ERROR for a window with an integration fault, a
/// reset of the plant or messages the recorder lost, or while the recorder is stopped; WARN
/// for a window with samples not sent to a blocked reader, refused inputs or actuator timeouts, overruns beyond
/// [`OVERRUN_TOLERANCE`], a stalled lockstep period, or once a `file` road has ended; OK
/// otherwise (back to OK once healthy).
pub fn report(header: Header, snap: &Snapshot, window: &mut Window, w: WindowCounts) -> DiagnosticArray {
    window.lateness_ns.sort_unstable();
    window.period_ns.sort_unstable();
    let c = snap.counters;
    let period_mean = if window.period_ns.is_empty() {
        0.0
    } else {
        window.period_ns.iter().sum::<u64>() as f64 / window.period_ns.len() as f64 * 1e-9
    };
    let f = |x: f64| format!("{x:.6e}");
    let mut values = vec![
        ("mode", snap.mode.to_string()),
        ("sim_time_s", format!("{:.6}", snap.sim_time)),
        ("rate_hz", snap.rate_hz.to_string()),
        ("real_time_factor_measured", format!("{:.4}", snap.real_time_factor)),
        ("ticks_in_window", window.lateness_ns.len().to_string()),
        ("period_mean_s", f(period_mean)),
        ("period_min_s", f(window.period_ns.first().map_or(0.0, |&x| x as f64 * 1e-9))),
        ("period_max_s", f(window.period_ns.last().map_or(0.0, |&x| x as f64 * 1e-9))),
        ("lateness_p50_s", f(pct(&window.lateness_ns, 0.5))),
        ("lateness_p99_s", f(pct(&window.lateness_ns, 0.99))),
        ("lateness_max_s", f(window.lateness_ns.last().map_or(0.0, |&x| x as f64 * 1e-9))),
        ("overruns_in_window", w.overruns.to_string()),
        ("overruns_total", c.overruns.to_string()),
        ("ticks_total", c.ticks.to_string()),
        ("early_steps_on_input", c.early_steps.to_string()),
        ("integration_faults", c.integration_faults.to_string()),
        ("plant_resets", c.plant_resets.to_string()),
        ("skipped_steps", c.skipped_steps.to_string()),
        ("refused_in_window", w.rejected.to_string()),
        ("publish_errors", c.publish_errors.to_string()),
        ("recorder_dropped", c.sink_dropped.to_string()),
        ("recorder_error", c.sink_error.clone()),
        ("last_fault", c.last_fault.clone()),
        ("blocked_reader_missed", c.blocked_reader_missed.to_string()),
        ("blocked_topics", c.blocked_topics.join(",")),
    ];
    if let Some(d) = snap.drift_s {
        values.push(("drift_s", f(d)));
    }
    if let Some(end) = c.road_file_ended_at_s {
        values.push(("road_file_ended_at_s", format!("{end:.6}")));
    }
    let mut values: Vec<(&str, String)> = values;
    values.extend(c.refusals.key_values().map(|(k, v)| (k, v.to_string())));
    values.extend(snap.extra.0.iter().cloned());
    let (level, message) = if w.faults > 0 || w.resets > 0 {
        (DiagnosticStatus::ERROR, format!("{} integration faults, {} resets to rest in the last window: {}", w.faults, w.resets, c.last_fault))
    } else if !c.sink_error.is_empty() {
        (DiagnosticStatus::ERROR, format!("recording stopped: {}", c.sink_error))
    } else if w.dropped > 0 {
        (DiagnosticStatus::ERROR, format!("the recorder lost {} messages in the last window (queue full)", w.dropped))
    } else if w.blocked_missed > 0 || !c.blocked_topics.is_empty() {
        let m = match c.blocked_topics.is_empty() {
            true => format!("{} samples not sent in the last window to a blocked reader (blocked_reader.timeout_s passed); its topic is read again", w.blocked_missed),
            false => format!(
                "{} samples not sent in the last window: a reader of {} does not take its samples (blocked_reader.timeout_s passed)",
                w.blocked_missed,
                c.blocked_topics.join(", ")
            ),
        };
        (DiagnosticStatus::WARN, m)
    } else if w.rejected > 0 {
        (DiagnosticStatus::WARN, format!("{} rejected inputs (or actuator timeouts) in the last window, {} overruns", w.rejected, w.overruns))
    } else if w.overruns as f64 > OVERRUN_TOLERANCE * (window.lateness_ns.len() as u64 + w.overruns) as f64 {
        let deadlines = window.lateness_ns.len() as u64 + w.overruns;
        (DiagnosticStatus::WARN, format!("{} overruns of {deadlines} deadlines in the last window (tolerance {} %)", w.overruns, OVERRUN_TOLERANCE * 100.0))
    } else if let Some(warning) = &snap.extra.1 {
        (DiagnosticStatus::WARN, warning.clone())
    } else if let Some(end) = c.road_file_ended_at_s {
        (DiagnosticStatus::WARN, format!("the road file ended at t = {end} s: its last heights are held"))
    } else {
        (DiagnosticStatus::OK, "running".to_string())
    };
    window.clear();
    DiagnosticArray {
        header,
        status: vec![DiagnosticStatus {
            level,
            name: snap.name.to_string(),
            message,
            hardware_id: snap.hardware_id.to_string(),
            values: values.into_iter().map(|(k, v)| KeyValue { key: k.to_string(), value: v }).collect(),
        }],
    }
}

/// The loop's newest report `last` while a write waits for a reader that does not take its
/// samples (`blocked_reader.*`): WARN, with `why` as its message and `blocked_write` among the
/// values. Sent by the transport from inside the wait, so that `/diagnostics` does not stand
/// still with the plant.
pub fn while_blocked(last: &DiagnosticArray, why: &str) -> DiagnosticArray {
    let mut d = last.clone();
    for s in &mut d.status {
        s.level = s.level.max(DiagnosticStatus::WARN);
        s.message = why.to_string();
        s.values.retain(|kv| kv.key != "blocked_write");
        s.values.push(KeyValue { key: "blocked_write".into(), value: why.to_string() });
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overruns_within_tolerance_are_values_and_refusals_warn() {
        let counters = Counters::default();
        let level = |overruns: u64, rejected: u64| {
            let snap = Snapshot {
                hardware_id: "h",
                name: "n",
                mode: "wall clock",
                sim_time: 1.0,
                rate_hz: 1000.0,
                drift_s: None,
                real_time_factor: 1.0,
                counters: &counters,
                extra: (Vec::new(), None),
            };
            let mut w = Window::default();
            for _ in 0..100 {
                w.push(1000, Some(1_000_000));
            }
            let d = report(Header::default(), &snap, &mut w, WindowCounts { overruns, rejected, ..Default::default() });
            (d.status[0].level, d.status[0].message.clone())
        };
        assert_eq!(level(0, 0).0, DiagnosticStatus::OK);
        assert_eq!(level(5, 0).0, DiagnosticStatus::OK, "5 of 105 deadlines: within 5 %");
        let (l, m) = level(6, 0);
        assert!(l == DiagnosticStatus::WARN && m.contains("6 overruns of 106 deadlines"), "{m}");
        let (l, m) = level(0, 1);
        assert!(l == DiagnosticStatus::WARN && m.contains("1 rejected"), "{m}");
    }

    #[test]
    fn histogram_quantiles_match_sorted_samples() {
        let mut h = Histogram::default();
        // 1..=1000 us, uniformly: p50 = 500 us, p99 = 990 us (bin upper edges: +1 us).
        for us in 1..=1000u64 {
            h.push(us * 1000 - 1);
        }
        assert!((h.quantile_s(0.5) - 500e-6).abs() < 1.5e-6, "{}", h.quantile_s(0.5));
        assert!((h.quantile_s(0.99) - 990e-6).abs() < 1.5e-6, "{}", h.quantile_s(0.99));
        assert!((h.fraction_above(900e-6) - 0.1).abs() < 0.002);
    }
}
