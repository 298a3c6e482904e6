#!/bin/sh
# Creates empty targets for every workspace member, so that the Dockerfile's
# dependency layer can `cargo build` the dependencies from the manifests and
# Cargo.lock alone (the source is copied in a later layer). CI runs the same
# script on a copy of the manifests and checks that cargo loads the result.
set -eu
mkdir -p src crates/core/src crates/core/benches crates/client/src
echo 'fn main() {}' > src/main.rs
: > src/lib.rs
: > crates/core/src/lib.rs
for b in astar preprocess dwa; do echo 'fn main() {}' > "crates/core/benches/$b.rs"; done
: > crates/client/src/lib.rs
echo 'fn main() {}' > crates/client/build.rs
