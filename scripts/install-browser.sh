#!/usr/bin/env bash
# Installs Debian's Chromium (and ChromeDriver) for the viewer's browser test,
# when it is not there yet. Needs root, as on the CI machines.
set -euo pipefail
if [ -x /usr/bin/chromium ]; then
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends chromium chromium-driver fonts-dejavu-core >/dev/null
