//! Detectors defined outside this crate, registered under a name:
//! [`register`] gives a [`DetectorKind::Plugin`] that builds, calibrates,
//! streams through a [`Monitor`](crate::Monitor) and is stored in a
//! calibration file like a built-in. Loading a calibration that names a
//! plug-in finds it by that name, so register it before loading.
//!
//! The registry is the process's: a name registered once stays for the
//! life of the process (its name and factory are never freed), and a name
//! is taken once.
//!
//! ```
//! use railfdi_detect::plugin;
//! use railfdi_detect::{DetectorConfig, DetectorKind, Prefilter};
//! let kind = plugin::register("doc_rms_twin", Prefilter::None, |config| {
//!     DetectorKind::Rms.build(config)
//! })?;
//! assert_eq!(kind.to_string(), "doc_rms_twin");
//! assert_eq!("doc_rms_twin".parse::<DetectorKind>()?, kind);
//! assert_eq!(kind.build(DetectorConfig::default())?.indicator_names()[0], "rms_fl");
//! assert!(plugin::register("doc_rms_twin", Prefilter::None, |c| DetectorKind::Rms.build(c)).is_err());
//! assert!(plugin::register("rms", Prefilter::None, |c| DetectorKind::Rms.build(c)).is_err());
//! # Ok::<(), railfdi_detect::DetectError>(())
//! ```

use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::Mutex;

use crate::builtin::DetectorKind;
use crate::config::{DetectorConfig, Prefilter};
use crate::detector::Detector;
use crate::error::{field, DetectError};

/// What builds a plug-in detector from its configuration.
pub type Factory = dyn Fn(DetectorConfig) -> Result<Box<dyn Detector>, DetectError> + Send + Sync;

/// A registered detector: its name, default prefilter and factory.
pub struct Plugin {
    name: &'static str,
    default_prefilter: Prefilter,
    build: Box<Factory>,
}

impl Plugin {
    /// The name it was registered under.
    pub const fn name(&self) -> &'static str {
        self.name
    }

    /// The prefilter it was registered with.
    pub const fn default_prefilter(&self) -> Prefilter {
        self.default_prefilter
    }

    /// Builds the detector with exactly `config`.
    pub fn build(&self, config: DetectorConfig) -> Result<Box<dyn Detector>, DetectError> {
        (self.build)(config)
    }
}

impl fmt::Debug for Plugin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Plugin")
            .field("name", &self.name)
            .field("default_prefilter", &self.default_prefilter)
            .finish_non_exhaustive()
    }
}

// names are unique in the registry, so a plug-in is its name
impl PartialEq for Plugin {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Eq for Plugin {}

impl Hash for Plugin {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.name.hash(state);
    }
}

static REGISTRY: Mutex<Vec<&'static Plugin>> = Mutex::new(Vec::new());

/// Registers `build` as the detector `name` (letters, digits and `_`,
/// `-`, `.`; not a built-in's name, not registered before), its default
/// prefilter `default_prefilter`. Returns its kind.
pub fn register(
    name: &str,
    default_prefilter: Prefilter,
    build: impl Fn(DetectorConfig) -> Result<Box<dyn Detector>, DetectError> + Send + Sync + 'static,
) -> Result<DetectorKind, DetectError> {
    let usable = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if !usable {
        return Err(field(
            "detector",
            format!("`{name}`: a plug-in's name is letters, digits, `_`, `-` and `.`"),
        ));
    }
    if DetectorKind::ALL.iter().any(|k| k.name() == name) {
        return Err(field(
            "detector",
            format!("`{name}` is a built-in detector's name"),
        ));
    }
    let mut registry = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    if registry.iter().any(|p| p.name == name) {
        return Err(field(
            "detector",
            format!("a plug-in `{name}` is registered already"),
        ));
    }
    let plugin: &'static Plugin = Box::leak(Box::new(Plugin {
        name: Box::leak(name.to_string().into_boxed_str()),
        default_prefilter,
        build: Box::new(build),
    }));
    registry.push(plugin);
    Ok(DetectorKind::Plugin(plugin))
}

/// The plug-in registered as `name`, if any.
pub fn registered(name: &str) -> Option<DetectorKind> {
    let registry = REGISTRY.lock().unwrap_or_else(|e| e.into_inner());
    registry
        .iter()
        .find(|p| p.name == name)
        .map(|p| DetectorKind::Plugin(p))
}
