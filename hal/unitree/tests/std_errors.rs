//! With feature `std` (the default), every error type of `hal_unitree` is a
//! `std::error::Error` whose message is its `Display`, and wrapping errors name what they wrap as
//! their source.

use hal_unitree::udp::UdpError;
use hal_unitree::{CodecError, ReceiveError};
use std::error::Error as StdError;

fn boxed<E: StdError + 'static>(e: E) -> Box<dyn StdError> {
    Box::new(e)
}

#[test]
fn every_unitree_error_boxes_into_a_std_error_with_a_message() {
    let crc = CodecError::Crc {
        computed: 1,
        stored: 2,
    };
    let errors = [
        boxed(crc),
        boxed(ReceiveError::Codec(crc)),
        boxed(ReceiveError::Stale { last: 9, got: 9 }),
        boxed(UdpError::Receive(ReceiveError::Codec(crc))),
        boxed(UdpError::Encode(CodecError::NonFinite { motor: Some(3) })),
        boxed(UdpError::Io(std::io::Error::from(
            std::io::ErrorKind::ConnectionRefused,
        ))),
        boxed(UdpError::NoSample),
    ];
    for e in &errors {
        assert!(!e.to_string().is_empty(), "{e:?} has an empty message");
    }
    assert_eq!(errors[1].to_string(), crc.to_string());
    assert_eq!(
        errors[3].to_string(),
        format!("LowState dropped: {crc}"),
        "the backend's message wraps the receiver's"
    );
    assert!(errors[2].to_string().contains("tick 9"));
}

#[test]
fn wrapping_errors_name_their_source() {
    let crc = CodecError::Crc {
        computed: 1,
        stored: 2,
    };
    let e = UdpError::Receive(ReceiveError::Codec(crc));
    let receive = e.source().expect("Receive has a source");
    assert_eq!(receive.to_string(), ReceiveError::Codec(crc).to_string());
    let codec = receive.source().expect("Codec has a source");
    assert_eq!(codec.to_string(), crc.to_string());
    assert!(UdpError::NoSample.source().is_none());
}
