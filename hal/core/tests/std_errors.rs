//! With feature `std` (which the crate's tests always enable), every error type of `hal` is a
//! `std::error::Error` whose message is its `Display`, and the safety layer's error keeps the
//! wrapped HAL's error as its source.

use hal::ErrorKind;
use hal::conformance::Violation;
use hal::mock::ScriptFull;
use hal::safety::{SafetyConfigError, SafetyError};
use std::error::Error as StdError;

fn boxed<E: StdError + 'static>(e: E) -> Box<dyn StdError> {
    Box::new(e)
}

#[test]
fn every_hal_error_boxes_into_a_std_error_with_a_message() {
    let errors = [
        boxed(ErrorKind::Crc),
        boxed(ScriptFull),
        boxed(SafetyConfigError::EmptyJointRange(4)),
        boxed(SafetyError::Inner(ErrorKind::Timeout)),
        boxed(SafetyError::<ErrorKind>::InvalidSample(ErrorKind::Stale)),
        boxed(SafetyError::<ErrorKind>::NonFiniteCommand),
        boxed(Violation::TickNotIncreasing {
            previous: 7,
            got: 7,
        }),
    ];
    for e in &errors {
        assert!(!e.to_string().is_empty(), "{e:?} has an empty message");
    }
    assert_eq!(errors[0].to_string(), "checksum mismatch");
    assert!(errors[2].to_string().contains("motor 4"));
}

#[test]
fn safety_error_names_the_wrapped_error_as_its_source() {
    let e = SafetyError::Inner(ErrorKind::Disconnected);
    let source = e.source().expect("Inner has a source");
    assert_eq!(source.to_string(), ErrorKind::Disconnected.to_string());
    assert!(
        SafetyError::<ErrorKind>::NonFiniteCommand
            .source()
            .is_none()
    );
}
