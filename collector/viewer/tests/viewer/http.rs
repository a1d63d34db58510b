//! A small HTTP/1.1 client for the tests: one request a connection, JSON bodies.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;

/// An answer.
#[derive(Debug)]
pub struct Reply {
    pub status: u16,
    pub content_type: String,
    pub body: Vec<u8>,
}

impl Reply {
    /// The body as JSON (panics, naming the body, when it is not).
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "status {}, body not JSON ({e}): {}",
                self.status,
                String::from_utf8_lossy(&self.body)
            )
        })
    }

    /// The `error` sentence of a refusal.
    pub fn error(&self) -> String {
        self.json()["error"]
            .as_str()
            .unwrap_or_default()
            .to_string()
    }
}

/// `method path` on `address` (`127.0.0.1:PORT`) with `body` as JSON.
pub fn request(
    address: &str,
    method: &str,
    path: &str,
    body: Option<&serde_json::Value>,
) -> std::io::Result<Reply> {
    request_raw(
        address,
        method,
        path,
        body.map(|b| b.to_string().into_bytes()).as_deref(),
    )
}

/// `method path` with `body` as it is, sent as JSON.
pub fn request_raw(
    address: &str,
    method: &str,
    path: &str,
    body: Option<&[u8]>,
) -> std::io::Result<Reply> {
    request_for_host(address, Some(address), method, path, body)
}

/// `method path` to `address` with the `Host` header `host` (none for `None`), as a page
/// that reached the address under another name would send it.
pub fn request_for_host(
    address: &str,
    host: Option<&str>,
    method: &str,
    path: &str,
    body: Option<&[u8]>,
) -> std::io::Result<Reply> {
    let mut stream = TcpStream::connect(address)?;
    stream.set_read_timeout(Some(Duration::from_secs(120)))?;
    let body = body.unwrap_or_default();
    let host = host.map(|h| format!("Host: {h}\r\n")).unwrap_or_default();
    let mut head = format!(
        "{method} {path} HTTP/1.1\r\n{host}Connection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    if !body.is_empty() {
        head.push_str("Content-Type: application/json; charset=utf-8\r\n");
    }
    head.push_str("\r\n");
    stream.write_all(head.as_bytes())?;
    stream.write_all(body)?;
    // Read by the answer's length: some servers (chromedriver) say `Connection: close` and
    // keep the socket open.
    let mut raw = Vec::new();
    let mut buffer = [0u8; 16 * 1024];
    loop {
        if let Some(reply) = complete(&raw) {
            return Ok(reply);
        }
        let n = stream.read(&mut buffer)?;
        if n == 0 {
            return parse(&raw, true).ok_or_else(|| {
                std::io::Error::other(format!(
                    "not an HTTP answer: {}",
                    String::from_utf8_lossy(&raw)
                ))
            });
        }
        raw.extend_from_slice(&buffer[..n]);
    }
}

/// The answer in `raw` once all of it has come.
fn complete(raw: &[u8]) -> Option<Reply> {
    parse(raw, false)
}

/// Parses `raw`; `None` while it is incomplete, unless `ended` (the connection closed).
fn parse(raw: &[u8], ended: bool) -> Option<Reply> {
    let end = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = std::str::from_utf8(&raw[..end]).ok()?;
    let mut lines = head.split("\r\n");
    let status = lines.next()?.split(' ').nth(1)?.parse().ok()?;
    let mut chunked = false;
    let mut length = None;
    let mut content_type = String::new();
    for line in lines {
        let (name, value) = line.split_once(':')?;
        let value = value.trim();
        match name.to_ascii_lowercase().as_str() {
            "transfer-encoding" => chunked = value.eq_ignore_ascii_case("chunked"),
            "content-type" => content_type = value.to_string(),
            "content-length" => length = value.parse::<usize>().ok(),
            _ => {}
        }
    }
    let rest = &raw[end + 4..];
    let body = match (chunked, length) {
        (true, _) => unchunk(rest)?,
        (false, Some(n)) => rest.get(..n)?.to_vec(),
        (false, None) if ended => rest.to_vec(),
        (false, None) => return None,
    };
    Some(Reply {
        status,
        content_type,
        body,
    })
}

fn unchunk(mut data: &[u8]) -> Option<Vec<u8>> {
    let mut body = Vec::new();
    loop {
        let line_end = data.windows(2).position(|w| w == b"\r\n")?;
        let size_text = std::str::from_utf8(&data[..line_end]).ok()?;
        let size = usize::from_str_radix(size_text.split(';').next()?.trim(), 16).ok()?;
        data = &data[line_end + 2..];
        if size == 0 {
            return Some(body);
        }
        body.extend_from_slice(data.get(..size)?);
        data = data.get(size + 2..)?;
    }
}
