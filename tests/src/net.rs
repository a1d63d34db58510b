//! Loopback ports for the bridge's tests and benchmark.

/// A TCP port on 127.0.0.1 that nothing listens on now (the OS picks it; it may be taken
/// again before it is used, which is unlikely within a test).
pub fn free_tcp_port() -> std::io::Result<u16> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(listener.local_addr()?.port())
}

/// A JSON file, if it exists and parses (status files are replaced whole, never half written).
pub fn read_json(path: &std::path::Path) -> Option<serde_json::Value> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}
