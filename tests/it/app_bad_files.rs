//! Loading each bad file of the engine's list leaves the loaded trial and
//! calibration exactly as they were, and shows the message.

use fingercal::app::AppState;

fn bad_files() -> Vec<(&'static str, Vec<u8>)> {
    let header = "t,base,theta2,theta3,theta4,x,y,z\n";
    let row = "0,0,0.1,0.2,0.1,-160,100,-2392\n";
    let many = |n: usize| header.to_string() + &row.repeat(n);
    let good = fingercal::kinematics::Model::index_finger().to_json();
    vec![
        ("missing_column.csv", b"t,theta2,theta4,x,y,z\n0,0.1,0.1,1,2,3\n".to_vec()),
        ("text.csv", format!("{}0,0,0.1,abc,0.1,1,2,3\n", many(12)).into_bytes()),
        ("nan.csv", format!("{}0,0,0.1,NaN,0.1,1,2,3\n", many(12)).into_bytes()),
        ("inf.csv", format!("{}0,0,0.1,inf,0.1,1,2,3\n", many(12)).into_bytes()),
        ("overflow.csv", format!("{}0,0,0.1,1e999,0.1,1,2,3\n", many(12)).into_bytes()),
        ("empty.csv", Vec::new()),
        ("header.csv", header.as_bytes().to_vec()),
        ("few.csv", many(3).into_bytes()),
        ("short.csv", format!("{}0,0,0.1\n", many(12)).into_bytes()),
        ("long.csv", format!("{}0,0,0.1,0.2,0.1,1,2,3,4\n", many(12)).into_bytes()),
        ("garbage.csv", (0..2048u32).map(|i| (i.wrapping_mul(2654435761) >> 11) as u8).collect()),
        ("dup.csv", b"t,theta2,theta3,theta4,x,y,z,x\n0,0.1,0.2,0.1,1,2,3,4\n".to_vec()),
        ("trunc.json", good.as_bytes()[..good.len() / 3].to_vec()),
        ("wrong_type.json", br#"{"poses": [{"theta2": "a"}]}"#.to_vec()),
        ("oversized.csv", vec![b' '; fingercal::limits::MAX_TRIAL_BYTES as usize + 1]),
        ("many_poses.csv", (header.to_string() + &row.repeat(fingercal::limits::MAX_POSES + 1)).into_bytes()),
    ]
}

#[test]
fn bad_files_leave_the_loaded_trial_unchanged() {
    let mut s = AppState::new();
    s.step();
    s.step();
    let trial = s.trial().clone();
    let params = s.cal.parameters().to_vec();
    let history = s.cal.history().len();
    for (name, bytes) in bad_files() {
        let err = s.load_trial(&bytes, name).expect_err(name);
        assert!(err.contains(name), "{name}: {err}");
        assert_eq!(s.error.as_deref(), Some(err.as_str()), "{name}: the message is shown");
        assert_eq!(s.trial(), &trial, "{name}: trial changed");
        assert_eq!(s.cal.parameters(), &params[..], "{name}: calibration changed");
        assert_eq!(s.cal.history().len(), history);
    }
    // A good file then loads and clears the message.
    let good = fingercal::samples::SAMPLES[1].text.as_bytes();
    s.load_trial(good, "trial2.csv").unwrap();
    assert!(s.error.is_none());
    assert_eq!(s.cal.iterations(), 0);
}
