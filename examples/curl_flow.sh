#!/usr/bin/env bash
# The README's flow with curl: upload the paper map, plan with both
# algorithms, fetch the grid, render a picture, simulate, delete.
#   bash examples/curl_flow.sh [BASE_URL]      (default http://127.0.0.1:8080)
# Set SKYPLAN_API_KEY when the server requires keys. Needs curl and python3.
set -euo pipefail
base="${1:-http://127.0.0.1:8080}"
auth=()
[ -n "${SKYPLAN_API_KEY:-}" ] && auth=(-H "Authorization: Bearer $SKYPLAN_API_KEY")
here="$(cd "$(dirname "$0")" && pwd)"
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }

id=$(curl -sS --fail-with-body "${auth[@]}" -H 'Content-Type: application/json' \
  --data-binary @"$here/paper/map.json" "$base/maps" | json 'd["id"]')
echo "map: $id"

for algorithm in standard improved; do
  curl -sS --fail-with-body "${auth[@]}" -H 'Content-Type: application/json' \
    -d "{\"map_id\":\"$id\",\"start\":[0.5,0.5],\"goal\":[49.5,49.5],\"algorithm\":\"$algorithm\"}" \
    "$base/plan/global" | json '"%-8s length %.2f, %d turns, %d key nodes" % (d["algorithm"], d["length"], d["turns"], len(d["key_nodes"]))'
done

curl -sS --fail-with-body "${auth[@]}" "$base/maps/$id/grid" \
  | json '"grid: %dx%d, %d runs" % (d["grid"]["width"], d["grid"]["height"], len(d["grid"]["runs"]))'

curl -sS --fail-with-body "${auth[@]}" -o /tmp/skyplan-paper.svg \
  "$base/maps/$id/render.svg?start=0.5,0.5&goal=49.5,49.5&plan=standard,improved&simulate=fusion"
echo "picture: /tmp/skyplan-paper.svg"

curl -sS --fail-with-body "${auth[@]}" -H 'Content-Type: application/json' \
  -d "{\"map_id\":\"$id\",\"start\":[0.5,0.5],\"goal\":[49.5,49.5],\"planner\":\"fusion\",\"unknown_obstacles\":[{\"type\":\"circle\",\"center\":[24,24],\"radius\":1}]}" \
  "$base/plan/simulate" | json '"fusion: %s, flown %.2f" % (d["outcome"], d["flown_length"])'

# An error is application/problem+json:
curl -sS "${auth[@]}" "$base/maps/0123456789abcdef0123456789abcdef"; echo

curl -sS --fail-with-body "${auth[@]}" -X DELETE "$base/maps/$id" -o /dev/null -w "delete: HTTP %{http_code}\n"
