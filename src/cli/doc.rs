//! `emns doc`: the script API reference and the editor definitions, generated from the
//! engine (`script::reference`). Without flags the reference goes to stdout; `--check`
//! compares the committed files with what this binary generates (exit 1 naming the first
//! difference), which the tests also do.

use super::CliError;
use crate::script::reference::Generated;
use std::path::{Path, PathBuf};

/// `emns doc`.
#[derive(clap::Args, Debug)]
pub struct DocArgs {
    /// Write the reference to DIR/script-api.md (the repository's is docs/).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write the Rhai definition files (.d.rhai, for the Rhai language server and editor
    /// plugins) into DIR (the repository's are in docs/definitions/).
    #[arg(long, value_name = "DIR")]
    definitions: Option<PathBuf>,
    /// Compare instead of writing: the files under --out / --definitions must equal what
    /// this binary generates.
    #[arg(long)]
    check: bool,
}

fn write_or_check(path: &Path, text: &str, check: bool) -> Result<(), CliError> {
    if check {
        let have = std::fs::read_to_string(path).map_err(|e| {
            CliError::input(format!(
                "{}: {e} — generate it with `emns doc --out … --definitions …`",
                path.display()
            ))
        })?;
        if have != text {
            let line = have
                .lines()
                .zip(text.lines())
                .position(|(a, b)| a != b)
                .map(|i| i + 1)
                .unwrap_or_else(|| have.lines().count().min(text.lines().count()) + 1);
            return Err(CliError {
                message: format!(
                    "{}: differs from the engine's registrations from line {line} — regenerate it with `emns doc --out docs --definitions docs/definitions`",
                    path.display()
                ),
                code: 1,
            });
        }
        return Ok(());
    }
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| CliError::input(format!("{}: {e}", d.display())))?;
    }
    std::fs::write(path, text).map_err(|e| CliError::input(format!("{}: {e}", path.display())))
}

pub fn run(a: DocArgs) -> Result<(), CliError> {
    let g = Generated::new().map_err(CliError::input)?;
    if a.out.is_none() && a.definitions.is_none() {
        print!("{}", g.markdown());
        return Ok(());
    }
    if let Some(dir) = &a.out {
        let p = dir.join("script-api.md");
        write_or_check(&p, &g.markdown(), a.check)?;
        if !a.check {
            println!(
                "{}: {} host functions, {} stdlib modules",
                p.display(),
                g.host.len(),
                g.stdlib.len()
            );
        }
    }
    if let Some(dir) = &a.definitions {
        for (rel, text) in &g.definitions {
            write_or_check(&dir.join(rel), text, a.check)?;
        }
        if !a.check {
            println!(
                "{}: {} definition files",
                dir.display(),
                g.definitions.len()
            );
        }
    }
    if a.check {
        println!("the reference and the definitions match the engine");
    }
    Ok(())
}
