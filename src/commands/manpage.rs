//! `emsopt manpage`: the manual pages (clap_mangen).

use crate::cli::Cli;
use anyhow::Result;
use std::path::Path;

/// `emsopt manpage`: the top page on standard output, or every command's page into `dir`
/// (each written whole, then renamed into place).
pub(crate) fn manpage(dir: Option<&Path>) -> Result<()> {
    let mut cmd = <Cli as clap::CommandFactory>::command().disable_help_subcommand(true);
    cmd.build();
    let Some(dir) = dir else {
        let mut page = Vec::new();
        clap_mangen::Man::new(cmd).render(&mut page)?;
        std::io::Write::write_all(&mut std::io::stdout(), &page)?;
        return Ok(());
    };
    if !dir.is_dir() {
        anyhow::bail!(
            "--dir {}: not an existing folder; create it first (mkdir -p)",
            dir.display()
        );
    }
    fn pages(cmd: &clap::Command, out: &mut Vec<(String, Vec<u8>)>) -> std::io::Result<()> {
        for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
            pages(sub, out)?;
        }
        let man = clap_mangen::Man::new(cmd.clone());
        let mut page = Vec::new();
        man.render(&mut page)?;
        out.push((man.get_filename(), page));
        Ok(())
    }
    let mut all = Vec::new();
    pages(&cmd, &mut all)?;
    for (name, page) in &all {
        emsopt_io::output::write_atomic(&dir.join(name), page)?;
    }
    println!("wrote {} manual pages into {}", all.len(), dir.display());
    Ok(())
}
