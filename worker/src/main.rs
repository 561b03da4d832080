//! The `worker` binary: parses arguments and calls the library.

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// dirloco's simulator: evaluates modular robots walking in a commanded direction.
#[derive(Parser)]
#[command(name = "worker", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a robot's layout: module poses, joints, grid cells and coupled hinges.
    Body {
        /// A built-in robot (spider9, spider13, spider17, gecko7, gecko12, gecko17, babyA,
        /// babyB, babyC) or the path of a robot file (Revolve .yaml, or this project's .json).
        robot: String,
        /// Print the documented JSON instead of a top view.
        #[arg(long)]
        json: bool,
    },
    /// Print a robot in this project's JSON body format (e.g. to convert a Revolve file).
    Convert {
        /// A built-in robot name or the path of a robot file.
        robot: String,
    },
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("worker: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Body { robot, json } => {
            let body = protocol::robot_file::load(&robot)?;
            let layout = protocol::Layout::new(&body, &protocol::Geometry::default())?;
            let text = if json {
                worker::body_view::to_json(&body, &layout)
            } else {
                worker::body_view::top_view(&body, &layout)
            };
            print!("{text}");
        }
        Command::Convert { robot } => {
            let body = protocol::robot_file::load(&robot).context("reading the robot")?;
            print!("{}", protocol::robot_file::to_json(&body));
        }
    }
    Ok(())
}
