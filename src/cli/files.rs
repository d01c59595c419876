//! [`FileArgs`]: the joint-data files to write, one `--FORMAT FILE` flag for each
//! [`Format`] and named by it (`--bvh`, `--c3d`, …), BVH toes and the text delimiter:
//! the Output Settings' formats on the command line (`live`, `export`; `serve` and
//! `trigger` through the capture's arguments).

use clap::{value_parser, Arg, ArgAction, ArgMatches, Args, Command, FromArgMatches};
use export::{Delimiter, Format};
use shapestudio::offline::JointFiles;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The joint-data files asked for. By hand rather than derived, so that its flags are
/// [`Format::ALL`]'s, each named by [`Format::name`] with [`Format::flag_help`] as its
/// help: a new format needs nothing here.
#[derive(Clone, Debug)]
pub struct FileArgs {
    paths: BTreeMap<Format, PathBuf>,
    /// BVH with toe joints.
    pub toes: bool,
    /// Commas between the numbers of GPO and Position/Bend/Twist text.
    pub comma: bool,
}

const TOES: &str = "toes";
const COMMA: &str = "comma";

impl FileArgs {
    pub fn files(&self) -> JointFiles {
        JointFiles::new(
            self.paths
                .iter()
                .map(|(format, path)| (*format, Some(path.clone()))),
            self.toes,
            self.delimiter(),
        )
    }

    /// Between the numbers of GPO and Position/Bend/Twist text (`--comma`).
    pub fn delimiter(&self) -> Delimiter {
        if self.comma {
            Delimiter::Comma
        } else {
            Delimiter::Space
        }
    }

    /// The file flags for a message: `--bvh, --c3d, --gpo, --mobu and/or --pbt`.
    pub fn flags() -> String {
        let flags: Vec<String> = Format::ALL
            .iter()
            .map(|format| format!("--{}", format.name()))
            .collect();
        match flags.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} and/or {last}", rest.join(", ")),
            None => String::new(),
        }
    }
}

impl Args for FileArgs {
    fn augment_args(mut cmd: Command) -> Command {
        for format in Format::ALL {
            cmd = cmd.arg(
                Arg::new(format.name())
                    .long(format.name())
                    .value_name("FILE")
                    .value_parser(value_parser!(PathBuf))
                    .action(ArgAction::Set)
                    .help(format.flag_help()),
            );
            // beside the file it shapes, as the Output Settings have it
            if format == Format::Bvh {
                cmd = cmd.arg(
                    Arg::new(TOES)
                        .long(TOES)
                        .action(ArgAction::SetTrue)
                        .help("BVH with toe joints (some packages take toes, some do not)"),
                );
            }
        }
        cmd.arg(Arg::new(COMMA).long(COMMA).action(ArgAction::SetTrue).help(
            "Commas between the numbers of the Global Position and Orientation and \
             Position/Bend/Twist text (files, and the server's GPO lines) instead of \
             spaces; MotionBuilder text stays space-delimited, as its plug-ins read it",
        ))
    }

    fn augment_args_for_update(cmd: Command) -> Command {
        Self::augment_args(cmd)
    }
}

impl FromArgMatches for FileArgs {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        Ok(FileArgs {
            paths: Format::ALL
                .into_iter()
                .filter_map(|format| {
                    Some((format, matches.get_one::<PathBuf>(format.name())?.clone()))
                })
                .collect(),
            toes: matches.get_flag(TOES),
            comma: matches.get_flag(COMMA),
        })
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        *self = FileArgs::from_arg_matches(matches)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Files {
        #[command(flatten)]
        files: FileArgs,
    }

    #[test]
    fn each_format_has_its_flag() {
        let args =
            Files::parse_from(["x", "--pbt", "p.txt", "--bvh", "b.bvh", "--toes", "--comma"]);
        let files = args.files.files();
        assert_eq!(
            files.files.into_iter().collect::<Vec<_>>(),
            [
                (Format::Bvh, PathBuf::from("b.bvh")),
                (Format::Pbt, PathBuf::from("p.txt"))
            ]
        );
        assert!(files.toes);
        assert_eq!(files.delimiter, Delimiter::Comma);
        let none = Files::parse_from(["x"]).files;
        assert!(none.files().is_empty() && !none.toes);
        assert_eq!(none.delimiter(), Delimiter::Space);
    }

    #[test]
    fn the_flags_read_as_a_list() {
        assert_eq!(
            FileArgs::flags(),
            "--bvh, --c3d, --gpo, --mobu and/or --pbt"
        );
    }
}
