//! The short version of the `fuzz_decoders` run (issue 13, deliverable 6): 120,000 random and
//! mutated inputs over every decoder, the plan message's included; any panic or round-trip
//! failure fails the test.
#![cfg(feature = "io")]

#[test]
fn issue_13_decoders_survive_random_and_mutated_inputs_and_round_trip() {
    let report = tools::fuzz::run(120_000, 13);
    assert_eq!(report.cases, 120_000);
    assert!(
        report.passed(),
        "{report:?} by decoder {:?}",
        tools::fuzz::DECODERS
    );
    // The mutations reach the field decoders: a good share of inputs is accepted, and the
    // round trip was checked on them.
    assert!(report.accepted > 20_000, "{report:?}");
    // Every decoder had its share, the plan message included, and some of each was accepted.
    for (k, name) in tools::fuzz::DECODERS.iter().enumerate() {
        assert!(
            report.cases_by_decoder[k] >= 120_000 / 7,
            "{name}: {report:?}"
        );
        assert!(report.accepted_by_decoder[k] > 1_000, "{name}: {report:?}");
    }
}
