//! What an experiment can choose, as data: every stage slot with its variants, default
//! variant and default parameters, and the experiment-wide choices. `photonlab stages`
//! prints it; the Python package's `photonlab.stages()` returns it.
use super::Stages;
use serde::Serialize;

/// One stage slot: what `--set SLOT=VARIANT` and `--set SLOT.PARAM=VALUE` accept.
#[derive(Clone, Debug, Serialize)]
pub struct SlotChoice {
    pub slot: &'static str,
    /// The pipeline stage the slot's variant runs in.
    pub stage: &'static str,
    pub variants: &'static [&'static str],
    pub default: &'static str,
    /// The default variant's parameters as RON text, e.g. `(count:100000,...)`.
    pub params: String,
}

/// An experiment-wide choice (`--set NAME=VALUE`, or `NAME: value` in the file).
#[derive(Clone, Debug, Serialize)]
pub struct WideChoice {
    pub name: &'static str,
    pub variants: &'static [&'static str],
    pub default: &'static str,
    pub about: &'static str,
}

/// Every choice an experiment makes.
#[derive(Clone, Debug, Serialize)]
pub struct Catalogue {
    pub slots: Vec<SlotChoice>,
    pub choices: Vec<WideChoice>,
}

/// The catalogue of this build's stages and choices.
pub fn catalogue() -> Catalogue {
    let d = Stages::default();
    let slots = d
        .slots()
        .into_iter()
        .map(|s| SlotChoice { slot: s.slot, stage: s.stage.name(), variants: Stages::variants_of(s.slot).unwrap_or(&[]), default: s.variant, params: s.params })
        .collect();
    let choices = vec![
        WideChoice { name: "light_sampling", variants: &["solid_angle", "area"], default: "solid_angle", about: "how shading points sample light triangles" },
        WideChoice {
            name: "direct_light",
            variants: &["mis", "ratio"],
            default: "mis",
            about: "ratio: Lambert's closed form x the shadow rays' visible fraction",
        },
    ];
    Catalogue { slots, choices }
}

/// The catalogue as `photonlab stages` prints it.
pub fn print(c: &Catalogue) -> String {
    let mut s = String::from("stage slots (set with --set SLOT=VARIANT or --set SLOT.PARAM=VALUE):\n");
    for slot in &c.slots {
        s.push_str(&format!("  {:<14} [{}] default {}{}\n", slot.slot, slot.variants.join(" | "), slot.default, slot.params));
    }
    s.push_str("experiment-wide choices (set with --set NAME=VALUE or `NAME: value` in the file):\n");
    for w in &c.choices {
        s.push_str(&format!("  {:<14} [{}] default {} ({})\n", w.name, w.variants.join(" | "), w.default, w.about));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The catalogue's defaults are the ones an experiment gets when it names none, and each
    /// default is one of its slot's variants.
    #[test]
    fn defaults_are_an_empty_experiments_choices() {
        let c = catalogue();
        let e = super::super::Experiment::from_str("(scene: \"x.obj\")", std::path::Path::new("e.ron")).unwrap();
        assert_eq!(c.slots.len(), Stages::SLOTS.len());
        for (slot, planned) in c.slots.iter().zip(e.stages.slots()) {
            assert_eq!((slot.slot, slot.default, slot.params.as_str()), (planned.slot, planned.variant, planned.params.as_str()));
            assert!(slot.variants.contains(&slot.default), "{}", slot.slot);
        }
        let wide = |n: &str| c.choices.iter().find(|w| w.name == n).map(|w| w.default);
        assert_eq!(wide("light_sampling"), Some(serde_plain(&e.light_sampling).as_str()));
        assert_eq!(wide("direct_light"), Some(serde_plain(&e.direct_light).as_str()));
        for w in &c.choices {
            for v in w.variants {
                let mut e = e.clone();
                e.set(&format!("{}={v}", w.name)).unwrap_or_else(|err| panic!("{}={v}: {err:#}", w.name));
            }
        }
    }

    fn serde_plain<T: Serialize>(v: &T) -> String {
        ron::to_string(v).unwrap_or_default()
    }
}
