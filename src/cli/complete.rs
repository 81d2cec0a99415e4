//! Completion scripts that complete values, not only flags.
//!
//! The options that name a tracker, a plant or a pose source are parsed with `FromStr`
//! (open: a user's crate registers names, named controllers arrive on the command line),
//! so clap knows no values for them. The script's command is therefore the parser's
//! with each such option given its values: the registry's trackers and plants (a user's
//! crate's own included), the log profiles, the figure formats, the schema names, the
//! built-in worlds. Only
//! the script is made from it; parsing stays as open as it was.

use crate::registry::Registry;
use clap::builder::PossibleValuesParser;

/// The values an option completes: by its id, and for `schema NAME` and the world
/// arguments (the built-in worlds; a path completes as a file name where no built-in
/// name matches, bash's `-o default`).
struct Values {
    trackers: Vec<String>,
    plants: Vec<String>,
    schemas: Vec<String>,
    worlds: Vec<String>,
}

impl Values {
    fn of(registry: &Registry) -> Self {
        Self {
            trackers: registry
                .tracker_names()
                .iter()
                .map(ToString::to_string)
                .collect(),
            plants: registry
                .plant_names()
                .iter()
                .map(ToString::to_string)
                .collect(),
            schemas: crate::schema::ALL
                .iter()
                .map(|(n, _)| n.to_string())
                .collect(),
            worlds: crate::world::builtin_names()
                .iter()
                .map(ToString::to_string)
                .collect(),
        }
    }

    /// The values of the argument `id` of the subcommand `command`, if it has a set.
    fn for_arg(&self, command: &str, id: &str) -> Option<Vec<String>> {
        let names = |v: &[&str]| v.iter().map(ToString::to_string).collect();
        match (command, id) {
            (_, "tracker") => Some(self.trackers.clone()),
            (_, "plant") => Some(self.plants.clone()),
            (_, "profile") => Some(names(&[
                crate::record::LogProfile::Foxglove.name(),
                crate::record::LogProfile::Ros2.name(),
            ])),
            (_, "ros_distro") => Some(
                crate::record::RosDistro::ALL
                    .iter()
                    .map(|d| d.name().to_string())
                    .collect(),
            ),
            (_, "pose_source") => Some(names(&[
                crate::control::PoseSource::Odometry.name(),
                crate::control::PoseSource::Truth.name(),
            ])),
            (_, "format") => Some(names(
                &crate::figure::export::Format::ALL.map(crate::figure::export::Format::name),
            )),
            ("schema", "name") => Some(self.schemas.clone()),
            ("run" | "sweep" | "calibrate", "world") | ("check", "paths") => {
                Some(self.worlds.clone())
            }
            _ => None,
        }
    }
}

/// `command` and its subcommands, each option with a set of values given them.
fn with_values(command: clap::Command, values: &Values) -> clap::Command {
    let name = command.get_name().to_string();
    command
        .mut_args(|arg| match values.for_arg(&name, arg.get_id().as_str()) {
            Some(set) => arg.value_parser(PossibleValuesParser::new(set)),
            None => arg,
        })
        .mut_subcommands(|sub| with_values(sub, values))
}

/// The completion script of `command` for `shell`, its values from `registry`.
pub(super) fn script(
    shell: clap_complete::Shell,
    command: clap::Command,
    registry: &Registry,
) -> anyhow::Result<Vec<u8>> {
    use clap_complete::Generator;
    let mut command = with_values(command, &Values::of(registry));
    command.build();
    let mut script = Vec::new();
    shell.try_generate(&command, &mut script)?;
    Ok(script)
}
