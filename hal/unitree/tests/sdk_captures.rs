//! Golden tests from Unitree's own SDK: packets that legged_sdk v3.8 produced and read (see
//! `tests/data/sdk-v3.8/README.md`).

use hal_unitree::encode_low_cmd;
use hal_unitree::wire::{LowCmd, Robot};

/// The captures, relative to the crate root.
const DATA: &str = "tests/data/sdk-v3.8";

fn hex_bytes(text: &str) -> Vec<u8> {
    let text = text.trim();
    assert_eq!(text.len() % 2, 0);
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16).unwrap())
        .collect()
}

fn capture(name: &str) -> Vec<u8> {
    let path = format!("{}/{DATA}/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn capture_text(name: &str) -> String {
    String::from_utf8(capture(name)).unwrap()
}

#[test]
fn default_low_cmd_is_the_sdks_init_cmd_data() {
    let sdk = hex_bytes(&capture_text("initcmd.sdk.hex"));
    let mut ours = [0u8; 614];
    encode_low_cmd(Robot::Go1, &LowCmd::default(), &mut ours).unwrap();
    assert_eq!(ours[..], sdk[..]);
}
