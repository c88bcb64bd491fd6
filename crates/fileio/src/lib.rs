//! pointlight's file I/O: every input read capped and judged by its first bytes ([`input`]),
//! every output written whole or not at all ([`write_atomic`], [`write_folder_atomic`]), with
//! temporary files and [`Scratch`] folders removed on errors and on signals, and the rows of a
//! CSV text ([`csv`]). Nothing here knows a file format beyond CSV's quoting.
#![warn(missing_docs)]

pub mod csv;
pub mod input;
mod output;

pub use output::{
    before_signal_exit, check_folder_writable, check_writable, remove_output, remove_temp_files_on_signals,
    write_atomic, write_folder_atomic, Scratch, STDOUT,
};
