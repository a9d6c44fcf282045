//! Code the benches share (each bench is its own crate and includes this module).
#![allow(dead_code)]

pub mod bvh_input;
pub mod table;

/// User + system CPU time of this process (Linux `/proc/self/stat`, 100 Hz ticks): on a
/// shared machine, work per CPU-second is the per-core figure that other processes do
/// not distort.
pub fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}
