//! The experiment parser (`Experiment::from_str`), then planning its stage slots and a
//! `--set` made of the input's last line.
#![no_main]
use libfuzzer_sys::fuzz_target;
use photonlab::experiment::Experiment;
use std::path::Path;
mod common;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let file = Path::new("fuzz.ron");
    if let Some(mut exp) = common::check(Experiment::from_str(text, file), file, data) {
        let _ = exp.stages.slots();
        if let Some(last) = text.lines().last() {
            let _ = exp.set(last);
            let _ = exp.to_ron();
        }
    }
});
