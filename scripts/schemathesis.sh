#!/usr/bin/env bash
# Schema fuzzing (issue 6): schemathesis against the running RELEASE server,
# over every HTTP operation of the checked-in spec except the WebSocket
# upgrade, with a fixed seed and a bounded number of examples. Every finding
# is a bug in the server or in the spec.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(bash scripts/pytools.sh schemathesis)
cargo build --release --locked --bin skyplan
exe=target/release/skyplan
work=$(mktemp -d)
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
SKYPLAN_ADDR="127.0.0.1:$port" SKYPLAN_DATABASE_URL="sqlite://$work/skyplan.db" SKYPLAN_LOG_FORMAT=json \
  "$exe" serve >"$work/server.log" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true; wait $pid 2>/dev/null || true; rm -rf "$work"' EXIT
for _ in $(seq 1 100); do
  "$exe" healthcheck --url "http://127.0.0.1:$port/healthz" 2>/dev/null && break
  sleep 0.1
done
# Seed real maps so that operations taking a map id reach the planners: the
# spec's own POST /maps example (the "demo" map, whose id the other examples
# use) and the paper scenario.
python3 -c 'import json; d=json.load(open("openapi/openapi.json")); print(json.dumps(d["paths"]["/maps"]["post"]["requestBody"]["content"]["application/json"]["example"]))' \
  > "$work/demo.json"
for body in "$work/demo.json" examples/paper/map.json; do
  curl -sf -o /dev/null -X POST -H 'Content-Type: application/json' \
    --data-binary @"$body" "http://127.0.0.1:$port/maps"
done

"$bin/schemathesis" --no-color run openapi/openapi.json \
  --url "http://127.0.0.1:$port" \
  --checks not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance \
  --exclude-path /plan/local \
  --seed 20261212 \
  --max-examples "${SCHEMATHESIS_MAX_EXAMPLES:-40}" \
  --request-timeout 20 \
  --workers 2 || { echo "schemathesis found problems; server log tail:" >&2; tail -50 "$work/server.log" >&2; exit 1; }
echo "schemathesis: no findings"
