//! The same requests over Zenoh, between hosts: key expressions, and the headers and payloads
//! as bytes.
//!
//! # Keys
//! A server of fleet `F` with server id `S` (its Zenoh session id) declares
//! - the liveliness token `torqued/F/S` ([`server_key`]): clients see servers come and go;
//! - the queryable `torqued/F/S/catalog` ([`catalog_key`]): an empty query is answered with the
//!   catalog's JSON ([`crate::Catalog`], `workers` included);
//! - the queryable `torqued/F/S/model/NAME` ([`model_key`]) per served model: a request.
//!
//! # A request and its answer
//! The query's attachment is the [`RequestHeader`] ([`REQUEST_HEADER_BYTES`] bytes, little
//! endian, field by field in declaration order), its payload the request's `f64` values
//! (little endian, the layout of the iceoryx2 path). The reply's attachment is the
//! [`ResponseHeader`] ([`RESPONSE_HEADER_BYTES`] bytes), its payload the answer's values (none
//! when the status is not ok). The server applies the same checks and answers with the same
//! status codes as over iceoryx2.

use crate::protocol::{RequestHeader, ResponseHeader};

/// The first segment of every key.
pub const ROOT: &str = "torqued";
/// The fleet a server or client belongs to unless told otherwise.
pub const DEFAULT_FLEET: &str = "default";

/// Bytes of an encoded [`RequestHeader`].
pub const REQUEST_HEADER_BYTES: usize = 40;
/// Bytes of an encoded [`ResponseHeader`].
pub const RESPONSE_HEADER_BYTES: usize = 56;

/// A fleet name must be one key segment: not empty, no `/`, none of Zenoh's wildcard or
/// reserved characters (`*`, `$`, `?`, `#`) and no white space.
pub fn validate_fleet(fleet: &str) -> Result<(), String> {
    if fleet.is_empty()
        || fleet
            .chars()
            .any(|c| matches!(c, '/' | '*' | '$' | '?' | '#') || c.is_whitespace())
    {
        return Err(format!(
            "fleet name '{fleet}' must be a non-empty word without '/', '*', '$', '?', '#' or \
             white space"
        ));
    }
    Ok(())
}

/// The liveliness token of a server: `torqued/FLEET/SERVER`.
pub fn server_key(fleet: &str, server: &str) -> String {
    format!("{ROOT}/{fleet}/{server}")
}

/// What matches every server's token in a fleet: `torqued/FLEET/*`.
pub fn fleet_servers_key(fleet: &str) -> String {
    format!("{ROOT}/{fleet}/*")
}

/// The server id in a token's key (its last segment).
pub fn server_of_key(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}

/// A server's catalog: `torqued/FLEET/SERVER/catalog`.
pub fn catalog_key(fleet: &str, server: &str) -> String {
    format!("{ROOT}/{fleet}/{server}/catalog")
}

/// Requests for one model: `torqued/FLEET/SERVER/model/NAME`.
pub fn model_key(fleet: &str, server: &str, model: &str) -> String {
    format!("{ROOT}/{fleet}/{server}/model/{model}")
}

/// What every model queryable of a server matches: `torqued/FLEET/SERVER/model/*`.
pub fn models_key(fleet: &str, server: &str) -> String {
    format!("{ROOT}/{fleet}/{server}/model/*")
}

/// The model a request's key names (its last segment).
pub fn model_of_key(key: &str) -> &str {
    key.rsplit('/').next().unwrap_or(key)
}

/// Reads little-endian words off a byte slice, front to back.
struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u32(&mut self) -> u32 {
        let (word, rest) = self.0.split_at(4);
        self.0 = rest;
        u32::from_le_bytes(word.try_into().expect("4 bytes"))
    }
    fn u64(&mut self) -> u64 {
        let (word, rest) = self.0.split_at(8);
        self.0 = rest;
        u64::from_le_bytes(word.try_into().expect("8 bytes"))
    }
}

/// Writes little-endian words into N bytes, front to back.
struct Writer<const N: usize> {
    bytes: [u8; N],
    at: usize,
}

impl<const N: usize> Default for Writer<N> {
    fn default() -> Self {
        Writer {
            bytes: [0; N],
            at: 0,
        }
    }
}

impl<const N: usize> Writer<N> {
    fn u32(&mut self, value: u32) {
        self.bytes[self.at..self.at + 4].copy_from_slice(&value.to_le_bytes());
        self.at += 4;
    }
    fn u64(&mut self, value: u64) {
        self.bytes[self.at..self.at + 8].copy_from_slice(&value.to_le_bytes());
        self.at += 8;
    }
}

impl RequestHeader {
    /// The header as it travels over Zenoh.
    pub fn to_le_bytes(&self) -> [u8; REQUEST_HEADER_BYTES] {
        let mut w = Writer::<REQUEST_HEADER_BYTES>::default();
        w.u32(self.version);
        w.u32(self.operation);
        w.u32(self.count);
        w.u32(self.dof);
        w.u64(self.request_id);
        w.u32(self.friction);
        w.u32(self.wrench_count);
        w.u32(self.links);
        w.u32(self.reference);
        w.bytes
    }

    /// The header of [`RequestHeader::to_le_bytes`]; `None` when `bytes` is not that long.
    pub fn from_le_bytes(bytes: &[u8]) -> Option<RequestHeader> {
        if bytes.len() != REQUEST_HEADER_BYTES {
            return None;
        }
        let mut r = Reader(bytes);
        Some(RequestHeader {
            version: r.u32(),
            operation: r.u32(),
            count: r.u32(),
            dof: r.u32(),
            request_id: r.u64(),
            friction: r.u32(),
            wrench_count: r.u32(),
            links: r.u32(),
            reference: r.u32(),
        })
    }
}

impl ResponseHeader {
    /// The header as it travels over Zenoh.
    pub fn to_le_bytes(&self) -> [u8; RESPONSE_HEADER_BYTES] {
        let mut w = Writer::<RESPONSE_HEADER_BYTES>::default();
        w.u32(self.version);
        w.u32(self.status);
        w.u64(self.request_id);
        w.u32(self.count);
        w.u32(self.dof);
        w.u32(self.detail_config);
        w.u32(self.detail_field);
        w.u32(self.detail_index);
        w.u32(self.detail_expected);
        w.u32(self.model_version);
        w.u32(0); // padding, as in memory
        w.u64(self.compute_ns);
        w.bytes
    }

    /// The header of [`ResponseHeader::to_le_bytes`]; `None` when `bytes` is not that long.
    pub fn from_le_bytes(bytes: &[u8]) -> Option<ResponseHeader> {
        if bytes.len() != RESPONSE_HEADER_BYTES {
            return None;
        }
        let mut r = Reader(bytes);
        let header = ResponseHeader {
            version: r.u32(),
            status: r.u32(),
            request_id: r.u64(),
            count: r.u32(),
            dof: r.u32(),
            detail_config: r.u32(),
            detail_field: r.u32(),
            detail_index: r.u32(),
            detail_expected: r.u32(),
            model_version: r.u32(),
            compute_ns: {
                r.u32(); // padding
                r.u64()
            },
        };
        Some(header)
    }
}

/// `f64` values as little-endian bytes: one copy of the whole slice on a little-endian host.
pub fn values_to_le_bytes(values: &[f64]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(values.len() * 8);
    append_le_bytes(&mut bytes, values);
    bytes
}

/// Appends `values` to `bytes` as [`values_to_le_bytes`] writes them.
pub fn append_le_bytes(bytes: &mut Vec<u8>, values: &[f64]) {
    if cfg!(target_endian = "little") {
        bytes.extend_from_slice(bytemuck::cast_slice(values));
    } else {
        bytes.extend(values.iter().flat_map(|v| v.to_le_bytes()));
    }
}

/// The values of [`values_to_le_bytes`] read from `reader`, which holds `len` bytes (a Zenoh
/// payload, fragmented or not): one copy on a little-endian host. `None` when `len` is not a
/// multiple of 8 or the reader ends early.
pub fn read_values(len: usize, reader: &mut impl std::io::Read) -> Option<Vec<f64>> {
    if !len.is_multiple_of(8) {
        return None;
    }
    let mut values = vec![0.0f64; len / 8];
    let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut values);
    reader.read_exact(bytes).ok()?;
    if cfg!(target_endian = "big") {
        for v in &mut values {
            *v = f64::from_bits(u64::from_le(v.to_bits()));
        }
    }
    Some(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_survive_their_bytes() {
        let request = RequestHeader {
            version: 5,
            operation: 9,
            count: 123_456,
            dof: 44,
            request_id: u64::MAX - 7,
            friction: 2,
            wrench_count: 3,
            links: 1,
            reference: 2,
        };
        assert_eq!(
            RequestHeader::from_le_bytes(&request.to_le_bytes()),
            Some(request)
        );
        let response = ResponseHeader {
            version: 5,
            status: 14,
            request_id: 1 << 40,
            count: 9,
            dof: 18,
            detail_config: 4,
            detail_field: 1,
            detail_index: 17,
            detail_expected: 1_000_000,
            model_version: 3,
            compute_ns: 123_456_789_012,
        };
        assert_eq!(
            ResponseHeader::from_le_bytes(&response.to_le_bytes()),
            Some(response)
        );
        assert_eq!(RequestHeader::from_le_bytes(&[0; 39]), None);
        assert_eq!(ResponseHeader::from_le_bytes(&[0; 57]), None);
    }

    #[test]
    fn values_survive_their_bytes() {
        let values = [0.0, -1.5, f64::MIN_POSITIVE, 1e300, std::f64::consts::PI];
        let bytes = values_to_le_bytes(&values);
        assert_eq!(bytes.len(), 40);
        assert_eq!(&bytes[8..16], &(-1.5f64).to_le_bytes());
        assert_eq!(
            read_values(40, &mut &bytes[..]).as_deref(),
            Some(&values[..])
        );
        assert_eq!(read_values(40, &mut &bytes[..32]), None);
        assert_eq!(read_values(39, &mut &bytes[..39]), None);
    }

    #[test]
    fn keys_name_fleet_server_and_model() {
        assert_eq!(
            model_key("lab", "abc", "panda"),
            "torqued/lab/abc/model/panda"
        );
        assert_eq!(model_of_key("torqued/lab/abc/model/panda"), "panda");
        assert_eq!(server_of_key(&server_key("lab", "abc")), "abc");
        assert!(validate_fleet("lab-2").is_ok());
        for bad in ["", "a/b", "a*", "a b", "$x"] {
            assert!(validate_fleet(bad).is_err(), "{bad}");
        }
    }
}
