//! Telling formats apart from their first bytes: FIT, ZIP, binary, the canonical CSV header.

use super::canonical::is_canonical_header;
use super::fit::looks_like_fit;

/// How much of a file's start is examined to tell text from binary, bytes.
pub(crate) const TEXT_HEAD_BYTES: usize = 64 * 1024;

pub(crate) fn is_zip(bytes: &[u8]) -> bool {
    bytes.starts_with(b"PK\x03\x04") || bytes.starts_with(b"PK\x05\x06")
}

/// Why bytes are not text, if they are not: a NUL byte or invalid UTF-8 near the start.
pub(crate) fn binary_reason(bytes: &[u8]) -> Option<String> {
    let head = &bytes[..bytes.len().min(TEXT_HEAD_BYTES)];
    if let Some(i) = memchr::memchr(0, head) {
        return Some(format!("a NUL byte at offset {i}"));
    }
    match std::str::from_utf8(head) {
        Ok(_) => None,
        // A multi-byte character cut by the 64 KiB window is fine.
        Err(e) if e.error_len().is_none() => None,
        Err(e) => Some(format!(
            "bytes that are not UTF-8 text at offset {}",
            e.valid_up_to()
        )),
    }
}

pub(crate) const UNKNOWN_FORMAT: &str =
    "expected a ride CSV (a header row, then one row per sample), \
     a FIT file, or a ZIP of a phyphox / Sensor Logger export";

/// The first line that is neither blank nor a `#` comment, without BOM and `\r`.
pub(crate) fn first_content_line(bytes: &[u8]) -> Option<&[u8]> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    bytes
        .split(|b| *b == b'\n')
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
        .find(|l| {
            let t = l.trim_ascii_start();
            !t.is_empty() && t[0] != b'#'
        })
}

/// Whether a file starting with `head` (at least [`TEXT_HEAD_BYTES`] of it, or all of it) is read
/// as the canonical CSV by [`super::read_ride`]: text, not FIT or ZIP, and its first content line,
/// complete within `head`, a canonical header.
pub(crate) fn is_canonical_start(head: &[u8]) -> bool {
    let Some(last_end) = memchr::memrchr(b'\n', head) else {
        return false;
    };
    !looks_like_fit(head)
        && !is_zip(head)
        && binary_reason(head).is_none()
        && first_content_line(&head[..=last_end]).is_some_and(is_canonical_header)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_text_are_told_apart() {
        assert!(binary_reason(b"time_s,acc\n1,2\n").is_none());
        assert!(binary_reason(b"ab\0cd").is_some());
        assert!(binary_reason(&[0xff, 0xfe, 0x41]).is_some());
        assert!(binary_reason("Zeit (s);Beschleunigung ä\n".as_bytes()).is_none());
    }
}
