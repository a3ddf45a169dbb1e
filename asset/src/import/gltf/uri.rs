//! The URIs of glTF buffers and images: `data:` URIs (base64) and relative references
//! (percent-encoded), decoded here rather than by `gltf::import`, whose relative-URI decoding
//! panics on a percent-encoding that is not UTF-8 (`urlencoding::decode(..).unwrap()` in
//! gltf 1.4.1; `tests/import_gltf.rs` shows it).

/// What a URI refers to.
#[derive(Debug, PartialEq, Eq)]
pub(super) enum Uri {
    /// The decoded bytes of a `data:` URI.
    Data(Vec<u8>),
    /// A path relative to the glTF file's folder, percent-decoded.
    Relative(String),
}

/// Why a URI is not read.
#[derive(Debug, PartialEq, Eq)]
pub(super) enum Refused {
    /// A scheme other than `data:` (`http:`, `file:`, ...: the importer reads local files in
    /// the asset's folder, and fetches nothing): a policy refusal.
    Scheme(String),
    /// A `data:` URI that is not base64, a percent-encoding that is malformed or not UTF-8.
    Malformed(String),
}

/// Decodes `uri`. Errors: [`Refused`].
pub(super) fn parse(uri: &str) -> Result<Uri, Refused> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((_, data)) = rest.split_once(";base64,") else {
            return Err(Refused::Malformed("a data: URI that is not base64".into()));
        };
        return base64(data).map(Uri::Data).map_err(Refused::Malformed);
    }
    // A scheme is letters, digits, `+`, `-`, `.` before the first `:`, before any `/`.
    if let Some(colon) = uri.find(':') {
        let scheme = &uri[..colon];
        if !scheme.is_empty()
            && !scheme.contains('/')
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.'))
        {
            return Err(Refused::Scheme(scheme.to_string()));
        }
    }
    percent_decode(uri)
        .map(Uri::Relative)
        .map_err(Refused::Malformed)
}

/// `%XX` sequences decoded; the result must be UTF-8.
fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent-encoding at byte {i} of {s:?}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("{s:?} percent-decodes to bytes that are not UTF-8"))
}

/// Standard base64 (RFC 4648, `+` and `/`), padding optional, no whitespace.
fn base64(s: &str) -> Result<Vec<u8>, String> {
    let digits = s.trim_end_matches('=');
    if s.len() - digits.len() > 2 {
        return Err("base64 with more than two padding characters".into());
    }
    let mut out = Vec::with_capacity(digits.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0;
    for (n, c) in digits.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => {
                return Err(format!(
                    "base64 has the character {:?} at {n}",
                    char::from(c)
                ));
            }
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("base64 ends in the middle of a byte".into());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_decodes_rfc_4648_vectors() {
        for (text, bytes) in [
            ("", ""),
            ("Zg==", "f"),
            ("Zm8=", "fo"),
            ("Zm9v", "foo"),
            ("Zm9vYg==", "foob"),
            ("Zm9vYmE=", "fooba"),
            ("Zm9vYmFy", "foobar"),
            ("Zm9vYmFy", "foobar"),
        ] {
            assert_eq!(base64(text).unwrap(), bytes.as_bytes(), "{text}");
            assert_eq!(
                base64(text.trim_end_matches('=')).unwrap(),
                bytes.as_bytes()
            );
        }
        assert_eq!(base64("//8=").unwrap(), [0xff, 0xff]);
        assert!(base64("Zm9v!").is_err());
        assert!(base64("Z").is_err());
        assert!(base64("Zg===").is_err());
    }

    #[test]
    fn uris_decode_or_say_why_not() {
        assert_eq!(
            parse("data:application/octet-stream;base64,Zm9v").unwrap(),
            Uri::Data(b"foo".to_vec())
        );
        assert_eq!(
            parse("my%20box.bin").unwrap(),
            Uri::Relative("my box.bin".into())
        );
        assert_eq!(
            parse("sub/dir:x.bin").unwrap(),
            Uri::Relative("sub/dir:x.bin".into())
        );
        let malformed = |u| match parse(u) {
            Err(Refused::Malformed(m)) => m,
            other => panic!("{u}: {other:?}"),
        };
        assert!(malformed("%FF.bin").contains("not UTF-8"));
        assert!(malformed("a%2").contains("percent"));
        assert_eq!(
            parse("http://example.com/a.bin"),
            Err(Refused::Scheme("http".into()))
        );
        assert_eq!(
            parse("file:///etc/passwd"),
            Err(Refused::Scheme("file".into()))
        );
        assert!(malformed("data:text/plain,hello").contains("base64"));
        // Percent-encoded `..` and `/` decode to a path the file-access policy then refuses.
        assert_eq!(
            parse("..%2F..%2Fetc%2Fpasswd").unwrap(),
            Uri::Relative("../../etc/passwd".into())
        );
    }
}
