//! Where a recording is read from, as often as a command needs it.

use std::io::Read;
use std::path::{Path, PathBuf};

use railfdi_recording::{samples as recording, RecordingError};
use railfdi_vehicle::Bogie;

/// Where a recording is read from, as often as needed: its file, or, for
/// what can be read only once (standard input, a named pipe, a process
/// substitution), a copy of it in a temporary file.
pub(crate) struct Source {
    path: PathBuf,
    name: String,
    _spool: Option<tempfile::NamedTempFile>,
}

impl Source {
    pub(crate) fn new(path: &Path) -> Result<Self, String> {
        let stdin = path.as_os_str() == "-";
        let once = stdin
            || (path.extension().is_none_or(|e| e != "parquet")
                && std::fs::metadata(path).is_ok_and(|m| !m.is_file()));
        let name = if stdin {
            "standard input".to_string()
        } else {
            path.display().to_string()
        };
        if !once {
            return Ok(Self {
                path: path.to_path_buf(),
                name,
                _spool: None,
            });
        }
        let copy_error = |e: std::io::Error| format!("a temporary copy of {name}: {e}");
        let mut spool = tempfile::NamedTempFile::new().map_err(copy_error)?;
        let mut input: Box<dyn Read> = if stdin {
            Box::new(std::io::stdin().lock())
        } else {
            Box::new(std::fs::File::open(path).map_err(|e| format!("{name}: {e}"))?)
        };
        std::io::copy(&mut input, spool.as_file_mut()).map_err(copy_error)?;
        Ok(Self {
            path: spool.path().to_path_buf(),
            name,
            _spool: Some(spool),
        })
    }

    /// The recording's name in messages.
    pub(crate) fn name(&self) -> &str {
        &self.name
    }

    /// The samples of `bogie`, from the start.
    pub(crate) fn open(
        &self,
        bogie: Bogie,
    ) -> Result<recording::Samples<Box<dyn Read>>, RecordingError> {
        if self._spool.is_none() {
            return recording::open(&self.path, bogie);
        }
        let file = std::fs::File::open(&self.path).map_err(|e| RecordingError::Io {
            path: PathBuf::from(&self.name),
            source: e,
        })?;
        recording::Samples::new(
            Box::new(std::io::BufReader::new(file)) as Box<dyn Read>,
            &self.name,
            bogie,
        )
    }

    /// Whether the recording has the trailing bogie's columns (or, in
    /// the long form, rows).
    pub(crate) fn has_trailing_bogie(&self) -> bool {
        !matches!(
            self.open(Bogie::Trailing),
            Err(RecordingError::NoCsvColumn { .. }
                | RecordingError::MissingColumn { .. }
                | RecordingError::TooFewRows { .. })
        )
    }
}
