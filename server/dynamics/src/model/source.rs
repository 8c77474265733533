//! Resolving a model argument: a built-in name, a file path (`.urdf`, DH `.toml` / `.json`), or
//! `name=path` to serve a file under a chosen name.

use std::path::Path;

use super::builtin::{builtin, builtin_names};
use super::dh::DhTable;
use super::joint_parameters::{apply_joint_parameters, side_file_of};
use super::urdf::{parse_urdf, UrdfOptions};
use super::{BuildOptions, Model, ModelError};

/// Largest model file read (bytes): far above any real robot description.
pub const MAX_MODEL_FILE_BYTES: u64 = 64 << 20;

/// Options that apply to models loaded from files.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions {
    /// How URDF files are read.
    pub urdf: UrdfOptions,
    /// How the model is built (dof order, inertia checks).
    pub build: BuildOptions,
}

/// Loads a model from a command-line style specification.
pub fn load_model(spec: &str, options: LoadOptions) -> Result<Model, ModelError> {
    let (name, target) = match spec.split_once('=') {
        Some((name, path)) if !name.is_empty() => (Some(name), path),
        _ => (None, spec),
    };
    let looks_like_path = target.contains('/')
        || target.ends_with(".urdf")
        || target.ends_with(".toml")
        || target.ends_with(".json");
    if !looks_like_path {
        if let Some(model) = builtin(target, options.build) {
            return model.map(|mut m| {
                if let Some(name) = name {
                    m.name = name.to_string();
                }
                m
            });
        }
        return Err(ModelError::Unknown {
            name: target.to_string(),
            known: builtin_names().join(", "),
        });
    }
    let path = Path::new(target);
    let text = read_model_file(path)?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("model")
        .to_string();
    let mut description = match path.extension().and_then(|e| e.to_str()) {
        Some("urdf") | Some("xml") => {
            let mut description = parse_urdf(&text, options.urdf)?;
            let side_file = side_file_of(path);
            if side_file.exists() {
                let side_text = read_model_file(&side_file)?;
                apply_joint_parameters(&side_text, &side_file, &mut description)?;
            }
            description
        }
        Some("toml") => DhTable::parse_toml(&text)?.to_description(&stem)?,
        Some("json") => DhTable::parse_json(&text)?.to_description(&stem)?,
        _ => {
            return Err(ModelError::Invalid(format!(
                "{target}: unknown file type (expected .urdf, .toml or .json)"
            )))
        }
    };
    // A URDF's robot name is often generic; the file stem (or the given name) says more.
    description.name = name.map(str::to_string).unwrap_or(stem);
    Model::build_with(&description, options.build)
}

/// Reads a model file, refusing one larger than [`MAX_MODEL_FILE_BYTES`] (or endless, like
/// `/dev/zero`) before it is read whole.
fn read_model_file(path: &Path) -> Result<String, ModelError> {
    use std::io::Read;
    let io = |reason: std::io::Error| ModelError::Io {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_MODEL_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_MODEL_FILE_BYTES {
        return Err(ModelError::Invalid(format!(
            "{}: larger than {} MiB; not a model file",
            path.display(),
            MAX_MODEL_FILE_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|_| {
        io(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not UTF-8 text",
        ))
    })
}
