//! The sweep's unit tests.

use super::*;

#[test]
fn axes_parse_and_refuse_with_the_reason() {
    let a = Axis::parse("velocity.k_v=5:20:4").unwrap();
    assert_eq!(a.values(), vec![5.0, 10.0, 15.0, 20.0]);
    assert_eq!(Axis::parse("velocity.k_v=7:9:1").unwrap().values(), [7.0]);
    let e = Axis::parse("velocity.kv=5:20:4").unwrap_err().to_string();
    assert!(e.contains("velocity.kv: not a numeric parameter"), "{e}");
    let e = Axis::parse("velocity.k_v=5:20").unwrap_err().to_string();
    assert!(e.contains("FROM:TO:COUNT"), "{e}");
    let e = Axis::parse("velocity.k_v=5:x:3").unwrap_err().to_string();
    assert!(e.contains("TO \"x\" is not a number"), "{e}");
    let e = Axis::parse("velocity.k_v=-5:20:3").unwrap_err().to_string();
    assert!(e.contains("velocity.k_v = -5: must be in"), "{e}");
    let e = Axis::parse("velocity.k_v=5:20:0").unwrap_err().to_string();
    assert!(e.contains("COUNT = 0"), "{e}");
}

#[test]
fn seeds_parse_and_refuse_naming_the_text() {
    assert_eq!(parse_seeds("1-4").unwrap(), [1, 2, 3, 4]);
    assert_eq!(parse_seeds("5, 3,9").unwrap(), [5, 3, 9]);
    assert_eq!(parse_seeds("0-999").unwrap().len(), 1000);
    for bad in ["", "4-1", "1-1001", "a", "1,,2", "1-x", "-3"] {
        let e = parse_seeds(bad).unwrap_err();
        assert_eq!(e.text, bad);
        assert_eq!(
            e.to_string(),
            format!("{bad:?}: seeds are a range like 1-4 or a list like 1,3,5")
        );
    }
}

#[test]
fn shards_partition_the_runs() {
    let s = Shard::parse("2/3").unwrap();
    assert!(s.takes(1) && s.takes(4) && !s.takes(0) && !s.takes(2));
    for bad in ["0/3", "4/3", "1", "a/b", "1/0"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}
