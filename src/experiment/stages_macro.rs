//! `define_stages!`: turns the registry's list of slots and variants into the modules of
//! `systems/`, the typed `Stages` struct of an experiment, and the lists the shared test
//! suites and `photonlab stages` iterate.
//!
//! For each slot it declares the module `systems::<slot>` with one file per variant
//! (`systems/<slot>/<variant>.rs`, whose `Params` type is the variant's parameters and
//! implements [`StageSystem`](crate::ecs::StageSystem)), and generates an enum with one
//! newtype variant per system, named as in the experiment file (`shade: path(spp: 64)`),
//! so that serde + ron report unknown names with the valid choices and the line and
//! column, and `--set` can switch variants or set a parameter by name. A variant written
//! `name = Type` uses `Type` and has no file of its own (the `off` variants).

/// See the module docs. Syntax:
/// `slot: Enum in Stage = default_variant { variant, other = path::Type, ... }, ...`
#[macro_export]
macro_rules! define_stages {
    (@module $var:ident) => { pub mod $var; };
    (@module $var:ident = $Params:ty) => {};
    (@params $slot:ident $var:ident) => { $slot::$var::Params };
    (@params $slot:ident $var:ident = $Params:ty) => { $Params };
    ( $( $(#[$sdoc:meta])* $slot:ident : $Enum:ident in $stage:ident = $default:ident { $( $var:ident $(= $Params:ty)? ),+ $(,)? } ),+ $(,)? ) => {
        $(
            $(#[$sdoc])*
            pub mod $slot { $( $crate::define_stages!(@module $var $(= $Params)?); )+ }

            $(#[$sdoc])*
            #[allow(non_camel_case_types)]
            #[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
            pub enum $Enum { $( $var($crate::define_stages!(@params $slot $var $(= $Params)?)), )+ }

            impl Default for $Enum {
                fn default() -> Self {
                    $( if stringify!($var) == stringify!($default) { return $Enum::$var(Default::default()); } )+
                    unreachable!("the registry names a default variant that is not in its list")
                }
            }

            impl $Enum {
                pub const NAMES: &'static [&'static str] = &[$(stringify!($var)),+];
                pub fn name(&self) -> &'static str { match self { $( $Enum::$var(_) => stringify!($var), )+ } }
                pub fn system(&self) -> &dyn $crate::ecs::StageSystem { match self { $( $Enum::$var(p) => p, )+ } }
                pub fn system_mut(&mut self) -> &mut dyn $crate::ecs::StageSystem { match self { $( $Enum::$var(p) => p, )+ } }
                pub fn with_name(name: &str) -> Option<Self> {
                    match name { $( stringify!($var) => Some($Enum::$var(Default::default())), )+ _ => None }
                }
                /// The variant's parameters as RON text (for reports).
                pub fn params_ron(&self) -> String {
                    match self { $( $Enum::$var(p) => ron::to_string(p).unwrap_or_default(), )+ }
                }
                pub fn set_param(&mut self, slot: &str, field: &str, value: &str) -> anyhow::Result<()> {
                    match self { $( $Enum::$var(p) => *p = $crate::experiment::overrides::set_field(p, slot, stringify!($var), field, value)?, )+ }
                    Ok(())
                }
            }
        )+

        /// The chosen variant (with its parameters) of every stage slot.
        #[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Stages { $( $(#[$sdoc])* #[serde(default)] pub $slot: $Enum, )+ }

        impl Stages {
            pub const SLOTS: &'static [&'static str] = &[$(stringify!($slot)),+];

            /// Every slot with the stage it runs in and its chosen system.
            pub fn slots(&self) -> Vec<$crate::experiment::SlotInfo<'_>> {
                vec![ $( $crate::experiment::SlotInfo {
                    slot: stringify!($slot),
                    stage: $crate::ecs::Stage::$stage,
                    variant: self.$slot.name(),
                    params: self.$slot.params_ron(),
                    system: self.$slot.system(),
                }, )+ ]
            }

            /// The valid variant names of a slot.
            pub fn variants_of(slot: &str) -> Option<&'static [&'static str]> {
                match slot { $( stringify!($slot) => Some($Enum::NAMES), )+ _ => None }
            }

            /// The default variant's name of a slot.
            pub fn default_of(slot: &str) -> Option<&'static str> {
                match slot { $( stringify!($slot) => Some(stringify!($default)), )+ _ => None }
            }

            /// The chosen system of a slot, to change its parameters in place.
            pub fn system_mut(&mut self, slot: &str) -> Option<&mut dyn $crate::ecs::StageSystem> {
                match slot { $( stringify!($slot) => Some(self.$slot.system_mut()), )+ _ => None }
            }

            /// `--set slot=variant`, `--set slot=variant(params...)` or
            /// `--set slot.field=value`.
            pub fn set(&mut self, slot: &str, field: Option<&str>, value: &str) -> anyhow::Result<()> {
                match slot {
                    $( stringify!($slot) => match field {
                        Some(f) => self.$slot.set_param(stringify!($slot), f, value),
                        None => { self.$slot = $crate::experiment::overrides::parse_variant::<$Enum>(stringify!($slot), value, $Enum::NAMES, $Enum::with_name)?; Ok(()) }
                    }, )+
                    _ => anyhow::bail!("unknown stage `{slot}`; the stages are: {}", Self::SLOTS.join(", ")),
                }
            }
        }
    };
}
