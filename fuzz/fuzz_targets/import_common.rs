//! Shared by the importer targets: the input is written to a file (the importers read paths) in
//! a folder of this process, and imported with the default options.

use std::path::PathBuf;

use pointlight_import::{import, Format, Options};

/// Imports `data` as a file called `name` in this process's scratch folder.
pub fn run(format: Format, name: &str, data: &[u8]) {
    thread_local! {
        static DIR: PathBuf = {
            let dir = std::env::temp_dir().join(format!("pointlight-fuzz-{}", std::process::id()));
            std::fs::create_dir_all(&dir).expect("scratch folder");
            dir
        };
    }
    DIR.with(|dir| {
        let path = dir.join(name);
        std::fs::write(&path, data).expect("scratch file");
        let _ = import(format, &path, &Options::default());
    });
}
