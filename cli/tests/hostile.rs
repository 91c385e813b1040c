//! Issue 20: attacks on the classroom server by strangers, students and teachers. Each proves the server stays up,
//! answers and loses nothing.

#![allow(clippy::unwrap_used)]

mod support;

use serde_json::json;
use support::{Server, add_teacher, join, teacher_with_class, temp_dir};

/// A crowd of wrong-password logins (no account needed) took ≈ 19 MiB each at once and brought the server down
/// with its workers. Now a few are checked at a time; the rest wait or are told to try again.
#[test]
fn a_crowd_of_wrong_password_logins_does_not_bring_the_server_down() {
    let dir = temp_dir("logins");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let statuses: Vec<u16> = std::thread::scope(|scope| {
        let calls: Vec<_> = (0..40)
            .map(|i| {
                let server = &server;
                scope.spawn(move || {
                    let name = if i % 2 == 0 { "ms-sato".to_owned() } else { format!("nobody-{i}") };
                    let body = json!({ "name": name, "password": "guess" });
                    server.call("POST", "/api/teachers/login", None, Some(body)).0
                })
            })
            .collect();
        calls.into_iter().map(|c| c.join().unwrap()).collect()
    });
    assert!(statuses.iter().all(|s| *s == 401 || *s == 503), "{statuses:?}");
    // Still up, and the real password still works.
    assert_eq!(server.call("GET", "/api/health", None, None).0, 200);
    let (teacher, _) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    assert_eq!(server.call("GET", "/api/me", Some(&teacher), None).0, 200);
}

/// PINs could be guessed without a lockout (only per address, easy to get round), and a PIN reset left the
/// guesser logged in.
#[test]
fn wrong_pins_lock_the_student_and_a_new_pin_logs_everyone_out() {
    let dir = temp_dir("pins");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let (teacher, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let aiko = join(&server, &code, "aiko");
    let me = server.ok("GET", "/api/me", Some(&aiko), None);
    let id = me["id"].as_i64().unwrap();
    let class = server.ok("GET", &format!("/api/classes/{code}"), Some(&teacher), None);
    let pin = class["students"].as_array().unwrap().iter().find(|s| s["id"] == id).unwrap()["pin"]
        .as_str()
        .unwrap()
        .to_owned();
    let login = |pin: &str| {
        server.call(
            "POST",
            &format!("/api/classes/{code}/login"),
            None,
            Some(json!({ "nickname": "aiko", "pin": pin })),
        )
    };
    let wrong = if pin == "000000" { "111111" } else { "000000" };
    for _ in 0..5 {
        assert_eq!(login(wrong).0, 401);
    }
    // Locked now, even with the right PIN: a guesser cannot go on, whatever address it uses.
    let locked = login(&pin);
    assert_eq!((locked.0, &locked.1["code"]), (429, &json!("pin_locked")), "{locked:?}");
    assert!(locked.1["params"]["secs"].as_i64().unwrap() >= 1);
    // The teacher gives a new PIN: the lock is lifted and every session of the old one ends.
    let fresh = server.ok("POST", &format!("/api/classes/{code}/students/{id}/pin"), Some(&teacher), Some(json!({})));
    assert_eq!(server.call("GET", "/api/me", Some(&aiko), None).0, 401, "the old session was not ended");
    let again = login(fresh["pin"].as_str().unwrap());
    assert_eq!(again.0, 200, "{again:?}");
    assert_eq!(login(&pin).0, 401, "the old PIN still works");
}

/// A teacher who changes a leaked password must end the sessions it opened.
#[test]
fn a_new_teacher_password_ends_the_old_sessions() {
    let dir = temp_dir("password");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let (teacher, _) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    add_teacher(&data, "ms-sato", "a-new-secret-7");
    assert_eq!(server.call("GET", "/api/me", Some(&teacher), None).0, 401);
    let (again, _) = teacher_with_class(&server, "ms-sato", "a-new-secret-7");
    assert_eq!(server.call("GET", "/api/me", Some(&again), None).0, 200);
}

/// Zero-width and right-to-left-override characters made look-alike classmates; full-width letters too.
#[test]
fn look_alike_nicknames_are_refused_or_taken() {
    let dir = temp_dir("nicknames");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let (_, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    join(&server, &code, "aiko");
    let try_join = |nickname: &str| {
        server.call("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": nickname })))
    };
    // The same name in full-width letters is the same name.
    let (status, taken) = try_join("ａｉｋｏ");
    assert_eq!((status, &taken["code"]), (409, &json!("nickname_taken")), "{taken}");
    for sneaky in ["ai\u{200b}ko", "\u{202e}okia", "aiko\u{2066}", "a\u{00ad}iko", "aik\u{fe0f}o"] {
        let (status, refused) = try_join(sneaky);
        assert_eq!((status, &refused["code"]), (422, &json!("control_character")), "{sneaky:?}: {refused}");
    }
    // Japanese names stay as typed; half-width kana become full-width.
    let kana = server.ok("POST", &format!("/api/classes/{code}/join"), None, Some(json!({ "nickname": "ｱｲｺ" })));
    assert_eq!(kana["student"]["nickname"], "アイコ");
}
