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
    if shell == clap_complete::Shell::Bash {
        script = with_file_kinds(String::from_utf8(script)?).into_bytes();
    }
    Ok(script)
}

/// Bash completes a world argument with `.toml` files and a log argument with `.mcap`
/// files and folders (bag directories) beside the names clap's script offers. clap's
/// generator has no hint for "files of one extension", so its completion function is
/// wrapped by one that adds them; completing anything else is left as it was.
const BASH_FILE_KINDS: &str = r#"
# Added by tracksim: world files (.toml) and logs (.mcap, bag directories) by kind.
_tracksim_with_files() {
    _tracksim "$@"
    local cur="${COMP_WORDS[COMP_CWORD]}" ext
    [[ ${COMP_CWORD} -eq 2 && ${cur} != -* ]] || return 0
    case "${COMP_WORDS[1]}" in
        run|sweep|calibrate|check) ext=toml ;;
        replay) ext=mcap ;;
        *) return 0 ;;
    esac
    local files
    mapfile -t files < <(compgen -f -X "!*.${ext}" -- "${cur}"; compgen -d -- "${cur}")
    if (( ${#files[@]} )); then
        COMPREPLY+=("${files[@]}")
        compopt -o filenames 2>/dev/null
    fi
    return 0
}
"#;

fn with_file_kinds(script: String) -> String {
    let script = script.replace(
        "complete -F _tracksim ",
        "complete -F _tracksim_with_files ",
    );
    let at = script
        .find("\nif [[ \"${BASH_VERSINFO")
        .unwrap_or(script.len());
    let (head, tail) = script.split_at(at);
    format!("{head}{BASH_FILE_KINDS}{tail}")
}
