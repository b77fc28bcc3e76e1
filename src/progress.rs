//! Progress bars on stderr for the long solves (indicatif), when stderr is a terminal.

/// Progress bars on stderr for the long solves, when stderr is a terminal.
pub(crate) struct Bars {
    pub(crate) on: bool,
    pub(crate) bar: std::sync::Mutex<Option<indicatif::ProgressBar>>,
}

impl Bars {
    pub(crate) fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        Bars {
            on: !quiet && std::io::stderr().is_terminal(),
            bar: std::sync::Mutex::new(None),
        }
    }
}

impl emsopt_core::progress::Progress for Bars {
    fn start(&self, what: &str, total: u64) {
        if !self.on {
            return;
        }
        let (bar, template) = if total > 0 {
            (
                indicatif::ProgressBar::new(total),
                "{msg:32} [{bar:40}] {pos}/{len} {elapsed_precise}",
            )
        } else {
            (
                indicatif::ProgressBar::new_spinner(),
                "{spinner} {msg:32} {pos} {elapsed_precise}",
            )
        };
        if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(what.to_string());
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }

    fn advance(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(b) = b.as_ref() {
                b.inc(n);
            }
        }
    }

    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(b) = b.take() {
                b.finish_and_clear();
            }
        }
    }
}
