//! The trajectory bundle: the verified artifact that `thbipc build` writes and the runtime plays.
//!
//! Layout (all integers little-endian):
//!
//! | bytes      | content                                                        |
//! |------------|----------------------------------------------------------------|
//! | 0..8       | magic `THBIPB\r\n` (the CR LF catches text-mode mangling)       |
//! | 8..12      | format version (`u32`)                                         |
//! | 12..16     | header length `h` (`u32`)                                      |
//! | 16..24     | sample block length `s` (`u64`)                                |
//! | 24..56     | SHA-256 of bytes `56..56+h+s`                                  |
//! | 56..56+h   | header: UTF-8 TOML ([`Header`])                                 |
//! | ..+s       | samples: per sample, one support byte then `f32`s ([`Samples`]) |
//!
//! Encoding is deterministic: the same bundle value gives the same bytes.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fmt;
use std::io::Write;
use std::path::Path;

pub const MAGIC: [u8; 8] = *b"THBIPB\r\n";
pub const FORMAT_VERSION: u32 = 1;
const PREFIX_LEN: usize = 56;

/// Which feet carry the robot at a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Support {
    #[serde(rename = "L")]
    Left,
    #[serde(rename = "R")]
    Right,
    #[serde(rename = "D")]
    Double,
}

impl Support {
    pub fn as_char(self) -> char {
        match self {
            Support::Left => 'L',
            Support::Right => 'R',
            Support::Double => 'D',
        }
    }

    fn to_byte(self) -> u8 {
        self.as_char() as u8
    }

    fn from_byte(b: u8) -> Option<Support> {
        match b {
            b'L' => Some(Support::Left),
            b'R' => Some(Support::Right),
            b'D' => Some(Support::Double),
            _ => None,
        }
    }
}

/// Where the inputs came from; the runtime refuses a bundle whose robot hash differs from the
/// robot description it is configured with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub thbipc_version: String,
    pub mission_name: String,
    /// SHA-256 (hex) of the mission's root source file.
    pub mission_sha256: String,
    /// SHA-256 (hex) of the robot description (URDF, then robot config TOML).
    pub robot_sha256: String,
    /// SHA-256 (hex) of the embedded stdlib (every file, sorted by path).
    pub stdlib_sha256: String,
}

/// A source location kept in the bundle (file name as the compiler printed it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceRef {
    pub file: String,
    pub start: u32,
    pub end: u32,
    pub line: u32,
    pub column: u32,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FootstepRecord {
    pub index: u32,
    /// `L` or `R`.
    pub foot: char,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub yaw: f64,
    /// Time the foot lands (s from the start of the bundle).
    pub t_touchdown: f64,
    /// Time the foot leaves again (s); the end of the bundle if it never does.
    pub t_liftoff: f64,
}

/// One line per footstep, rounded to 1 mm, 0.1° and 1 ms: `inspect` prints it and the golden
/// summaries hold it.
impl fmt::Display for FootstepRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "#{:<3} {} x {:+.3} y {:+.3} z {:+.3} yaw {:+6.1}°  down {:7.3} s  up {:7.3} s",
            self.index,
            self.foot,
            self.x,
            self.y,
            self.z,
            self.yaw.to_degrees(),
            self.t_touchdown,
            self.t_liftoff
        )
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseRecord {
    /// e.g. `stand`, `double_support`, `single_support`, `kick_strike`.
    pub kind: String,
    pub t_start: f64,
    pub t_end: f64,
    pub support: Support,
    /// Index of the mission statement (after expansion) that produced the phase.
    pub statement: u32,
    pub source: SourceRef,
}

/// Verification figures of one statement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StatementSummary {
    pub statement: u32,
    pub source: SourceRef,
    /// Smallest distance of the ZMP inside the support polygon (m).
    pub min_zmp_margin: f64,
    /// Largest |torque| / effort limit over all joints.
    pub peak_torque_ratio: f64,
    /// Largest |velocity| / velocity limit over all joints.
    pub peak_velocity_ratio: f64,
    /// Bus load of the control cycle (fraction of the bit rate, worst-case stuffing).
    pub bus_load: f64,
}

/// Everything but the sample streams.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub provenance: Provenance,
    pub robot: String,
    /// Control period (s).
    pub control_period: f64,
    pub sample_count: u64,
    /// URDF joint names in stream order.
    pub joint_names: Vec<String>,
    pub footsteps: Vec<FootstepRecord>,
    pub phases: Vec<PhaseRecord>,
    pub summary: Vec<StatementSummary>,
}

/// Per-sample streams; sample `k` is at time `k * control_period`. World frame, SI units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Samples {
    pub support: Vec<Support>,
    /// Pelvis origin x, y, z (m) and roll, pitch, yaw (rad).
    pub base: Vec<[f32; 6]>,
    /// Joint positions (rad), `joint_names.len()` per sample, row-major.
    pub joints: Vec<f32>,
    pub com: Vec<[f32; 3]>,
    /// Full-multibody ZMP (m).
    pub zmp: Vec<[f32; 2]>,
    /// Planned ZMP reference (m).
    pub zmp_ref: Vec<[f32; 2]>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Bundle {
    pub header: Header,
    pub samples: Samples,
}

#[derive(Debug, PartialEq)]
pub enum BundleError {
    NotABundle,
    UnsupportedVersion(u32),
    Truncated,
    HashMismatch,
    Malformed(String),
}

impl fmt::Display for BundleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BundleError::NotABundle => write!(f, "not a thbipc bundle (bad magic number)"),
            BundleError::UnsupportedVersion(v) => {
                write!(f, "bundle format version {v} is not supported (this thbipc reads version {FORMAT_VERSION})")
            }
            BundleError::Truncated => write!(f, "bundle is truncated"),
            BundleError::HashMismatch => {
                write!(f, "bundle content hash does not match: the file was modified or corrupted")
            }
            BundleError::Malformed(why) => write!(f, "bundle is malformed: {why}"),
        }
    }
}

impl std::error::Error for BundleError {}

impl Bundle {
    pub fn joint_count(&self) -> usize {
        self.header.joint_names.len()
    }

    pub fn sample_count(&self) -> usize {
        self.samples.support.len()
    }

    /// Joint positions of sample `k` (rad).
    pub fn joints_at(&self, k: usize) -> &[f32] {
        let n = self.joint_count();
        &self.samples.joints[k * n..(k + 1) * n]
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let header = toml::to_string(&self.header).expect("bundle header serialises to TOML");
        let n = self.sample_count();
        let nj = self.joint_count();
        let mut samples = Vec::with_capacity(n * (1 + 4 * (13 + nj)));
        for k in 0..n {
            samples.push(self.samples.support[k].to_byte());
            let floats = self.samples.base[k]
                .iter()
                .chain(self.joints_at(k))
                .chain(&self.samples.com[k])
                .chain(&self.samples.zmp[k])
                .chain(&self.samples.zmp_ref[k]);
            for v in floats {
                samples.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut out = Vec::with_capacity(PREFIX_LEN + header.len() + samples.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&(samples.len() as u64).to_le_bytes());
        let mut hasher = Sha256::new();
        hasher.update(header.as_bytes());
        hasher.update(&samples);
        out.extend_from_slice(&hasher.finalize());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(&samples);
        out
    }

    /// Decodes and verifies a bundle: magic, version, lengths, hash, then contents.
    pub fn from_bytes(bytes: &[u8]) -> Result<Bundle, BundleError> {
        if bytes.len() < 8 || bytes[..8] != MAGIC {
            return Err(BundleError::NotABundle);
        }
        if bytes.len() < PREFIX_LEN {
            return Err(BundleError::Truncated);
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(BundleError::UnsupportedVersion(version));
        }
        let header_len = u32::from_le_bytes(bytes[12..16].try_into().expect("4 bytes")) as usize;
        let samples_len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
        let body = &bytes[PREFIX_LEN..];
        let expected_len = (header_len as u64).checked_add(samples_len).ok_or(BundleError::Truncated)?;
        if body.len() as u64 != expected_len {
            return Err(if (body.len() as u64) < expected_len {
                BundleError::Truncated
            } else {
                BundleError::HashMismatch
            });
        }
        if Sha256::digest(body)[..] != bytes[24..56] {
            return Err(BundleError::HashMismatch);
        }
        let (header_bytes, sample_bytes) = body.split_at(header_len);
        let header_text =
            std::str::from_utf8(header_bytes).map_err(|_| BundleError::Malformed("header is not UTF-8".into()))?;
        let header: Header =
            toml::from_str(header_text).map_err(|e| BundleError::Malformed(e.message().to_string()))?;
        let samples = decode_samples(&header, sample_bytes)?;
        Ok(Bundle { header, samples })
    }

    /// Writes the bundle atomically: a temporary file in the same folder, synced, then renamed,
    /// so a reader never sees a half-written bundle.
    pub fn write_atomic(&self, path: &Path) -> std::io::Result<()> {
        let bytes = self.to_bytes();
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("bundle");
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    pub fn read(path: &Path) -> Result<Result<Bundle, BundleError>, std::io::Error> {
        std::fs::read(path).map(|b| Bundle::from_bytes(&b))
    }
}

fn decode_samples(header: &Header, bytes: &[u8]) -> Result<Samples, BundleError> {
    let nj = header.joint_names.len();
    let record = 1 + 4 * (13 + nj);
    let n = usize::try_from(header.sample_count).map_err(|_| BundleError::Malformed("sample count".into()))?;
    if n.checked_mul(record) != Some(bytes.len()) {
        return Err(BundleError::Malformed(format!(
            "sample block is {} bytes, expected {} samples of {record} bytes",
            bytes.len(),
            n
        )));
    }
    let mut s = Samples {
        support: Vec::with_capacity(n),
        base: Vec::with_capacity(n),
        joints: Vec::with_capacity(n * nj),
        com: Vec::with_capacity(n),
        zmp: Vec::with_capacity(n),
        zmp_ref: Vec::with_capacity(n),
    };
    for (k, rec) in bytes.chunks_exact(record).enumerate() {
        let support = Support::from_byte(rec[0])
            .ok_or_else(|| BundleError::Malformed(format!("sample {k}: bad support byte")))?;
        let f: Vec<f32> =
            rec[1..].chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))).collect();
        s.support.push(support);
        s.base.push(f[0..6].try_into().expect("6"));
        s.joints.extend_from_slice(&f[6..6 + nj]);
        s.com.push(f[6 + nj..9 + nj].try_into().expect("3"));
        s.zmp.push(f[9 + nj..11 + nj].try_into().expect("2"));
        s.zmp_ref.push(f[11 + nj..13 + nj].try_into().expect("2"));
    }
    Ok(s)
}

/// SHA-256 as lowercase hex.
pub fn sha256_hex(parts: &[&[u8]]) -> String {
    let mut h = Sha256::new();
    for p in parts {
        h.update(p);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> Bundle {
        let src = SourceRef { file: "a.walk".into(), start: 0, end: 4, line: 1, column: 1 };
        Bundle {
            header: Header {
                provenance: Provenance {
                    thbipc_version: "0.1.0".into(),
                    mission_name: "m".into(),
                    mission_sha256: sha256_hex(&[b"m"]),
                    robot_sha256: sha256_hex(&[b"r"]),
                    stdlib_sha256: sha256_hex(&[b"s"]),
                },
                robot: "thbip2".into(),
                control_period: 0.005,
                sample_count: 2,
                joint_names: vec!["a".into(), "b".into()],
                footsteps: vec![FootstepRecord {
                    index: 0,
                    foot: 'L',
                    x: 0.0,
                    y: 0.05,
                    z: 0.0,
                    yaw: 0.0,
                    t_touchdown: 0.0,
                    t_liftoff: 0.01,
                }],
                phases: vec![PhaseRecord {
                    kind: "stand".into(),
                    t_start: 0.0,
                    t_end: 0.01,
                    support: Support::Double,
                    statement: 0,
                    source: src.clone(),
                }],
                summary: vec![StatementSummary {
                    statement: 0,
                    source: src,
                    min_zmp_margin: 0.03,
                    peak_torque_ratio: 0.2,
                    peak_velocity_ratio: 0.1,
                    bus_load: 0.4,
                }],
            },
            samples: Samples {
                support: vec![Support::Double, Support::Left],
                base: vec![[0.0, 0.0, 0.6, 0.0, 0.0, 0.0], [0.01, 0.0, 0.6, 0.0, 0.0, 0.1]],
                joints: vec![0.1, -0.2, 0.3, -0.4],
                com: vec![[0.0, 0.0, 0.5], [0.01, 0.0, 0.5]],
                zmp: vec![[0.0, 0.0], [0.01, 0.0]],
                zmp_ref: vec![[0.0, 0.0], [0.01, 0.0]],
            },
        }
    }

    #[test]
    fn round_trips_and_is_deterministic() {
        let b = tiny();
        let bytes = b.to_bytes();
        assert_eq!(bytes, b.to_bytes());
        assert_eq!(Bundle::from_bytes(&bytes).unwrap(), b);
    }

    #[test]
    fn refuses_tampering_truncation_and_foreign_files() {
        let bytes = tiny().to_bytes();
        let mut flipped = bytes.clone();
        *flipped.last_mut().unwrap() ^= 1;
        assert_eq!(Bundle::from_bytes(&flipped), Err(BundleError::HashMismatch));
        assert_eq!(Bundle::from_bytes(&bytes[..bytes.len() - 3]), Err(BundleError::Truncated));
        assert_eq!(Bundle::from_bytes(b"P5\n384 384\n"), Err(BundleError::NotABundle));
        let mut future = bytes.clone();
        future[8] = 9;
        assert_eq!(Bundle::from_bytes(&future), Err(BundleError::UnsupportedVersion(9)));
    }
}
