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

/// The lock was read before a PIN was compared and set after: a burst of guesses sent at once was compared in
/// full. Now a try is taken and counted in one statement, so a burst gets the free tries and no more.
#[test]
fn a_burst_of_pin_guesses_gets_only_the_free_tries() {
    let dir = temp_dir("pin-burst");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start(&data);
    let (_, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    join(&server, &code, "aiko");
    let answers: Vec<(u16, serde_json::Value)> = std::thread::scope(|scope| {
        let guesses: Vec<_> = (0..30)
            .map(|i| {
                let (server, code) = (&server, &code);
                scope.spawn(move || {
                    let body = json!({ "nickname": "aiko", "pin": format!("{:06}", 900_000 + i) });
                    server.call("POST", &format!("/api/classes/{code}/login"), None, Some(body))
                })
            })
            .collect();
        guesses.into_iter().map(|g| g.join().unwrap()).collect()
    });
    let compared = answers.iter().filter(|(_, body)| body["code"] == "wrong_pin").count();
    assert!(compared <= 5, "{compared} guesses compared: {answers:?}");
    // (200 only if a guess happens to be the PIN: one chance in 30 000.)
    assert!(answers.iter().all(|(status, _)| [200, 401, 429].contains(status)), "{answers:?}");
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
    // A token in the URL ends up in logs and histories: only the live standings stream takes one.
    assert_eq!(server.call("GET", &format!("/api/me?access_token={again}"), None, None).0, 401);
    assert_eq!(server.call("GET", &format!("/api/classes?access_token={again}"), None, None).0, 401);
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

/// A connection from `from` (another loopback address is another client) to the server, sending nothing.
fn half_open(from: &str, server: &Server) -> Option<std::net::TcpStream> {
    let to: std::net::SocketAddr = server.url.trim_start_matches("http://").parse().unwrap();
    let socket = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).ok()?;
    socket.bind(&format!("{from}:0").parse::<std::net::SocketAddr>().unwrap().into()).ok()?;
    socket.connect_timeout(&to.into(), std::time::Duration::from_secs(2)).ok()?;
    Some(socket.into())
}

/// 1 100 half-open connections stopped the server answering. Now one address gets only its share, the rest are
/// closed at the door, idle ones are closed after the idle time, and everyone else is still served.
#[test]
fn a_crowd_of_half_open_connections_does_not_stop_the_server_answering() {
    use std::io::Read as _;
    let dir = temp_dir("half-open");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start_with(&[
        "--workers",
        "1",
        "--data",
        &data.to_string_lossy(),
        "--max-connections-per-address",
        "50",
        "--idle-secs",
        "2",
    ]);
    let crowd: Vec<std::net::TcpStream> = (0..1100).filter_map(|_| half_open("127.0.0.2", &server)).collect();
    assert!(!crowd.is_empty(), "could not connect from 127.0.0.2");
    // Another client is answered at once.
    assert_eq!(server.call("GET", "/api/health", None, None).0, 200);
    // Connections beyond the address's 50 were closed at the door; after the idle time the rest are closed too.
    std::thread::sleep(std::time::Duration::from_secs(4));
    let mut still_open = 0;
    for stream in &crowd {
        let mut stream = stream;
        stream.set_read_timeout(Some(std::time::Duration::from_millis(20))).unwrap();
        let mut byte = [0u8; 1];
        // Closed by the server: a read gives end of file (0) or a reset; open: it times out.
        let open = matches!(stream.read(&mut byte),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock || e.kind() == std::io::ErrorKind::TimedOut);
        still_open += usize::from(open);
    }
    assert_eq!(still_open, 0, "idle connections are closed");
    drop(crowd);
    assert_eq!(server.call("GET", "/api/health", None, None).0, 200);
}

/// 30 students behind one school address saw 13 % of their status polls refused: the rate limit counted them as
/// one client. Now each session has its own limit (and the address a ceiling ten times higher), while a client
/// without a session is still held to the limit.
#[test]
fn a_class_behind_one_address_is_not_throttled_but_a_flood_without_a_session_is() {
    let dir = temp_dir("nat");
    let data = dir.join("data");
    add_teacher(&data, "ms-sato", "tea-time-42");
    let server = Server::start_with(&["--workers", "1", "--data", &data.to_string_lossy(), "--rate", "30"]);
    let (_, code) = teacher_with_class(&server, "ms-sato", "tea-time-42");
    let students: Vec<String> = (0..30)
        .map(|i| {
            std::thread::sleep(std::time::Duration::from_millis(40));
            join(&server, &code, &format!("student{i}"))
        })
        .collect();
    // Each polls its status four times a second for two seconds: 240 requests a second from one address.
    let refused: usize = std::thread::scope(|scope| {
        let polls: Vec<_> = students
            .iter()
            .map(|token| {
                let server = &server;
                scope.spawn(move || {
                    (0..8)
                        .filter(|_| {
                            std::thread::sleep(std::time::Duration::from_millis(250));
                            server.call("GET", "/api/me", Some(token), None).0 == 429
                        })
                        .count()
                })
            })
            .collect();
        polls.into_iter().map(|p| p.join().unwrap()).sum()
    });
    assert_eq!(refused, 0, "polls refused");
    // One client without a session, as fast as it can: held to 30 a second (after a burst of 120).
    let flood = (0..400).filter(|_| server.call("GET", "/api/health", None, None).0 == 429).count();
    assert!(flood > 100, "{flood} of 400 refused");
}
