//! Rebuilds the server when a migration is added (the embedded folder, `store/migrations.rs`, is otherwise only
//! watched file by file).

fn main() {
    println!("cargo::rerun-if-changed=migrations");
}
