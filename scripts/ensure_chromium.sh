#!/usr/bin/env bash
# Installs Debian's headless Chromium for the browser test when it is missing.
# Runs as root on CI and developer machines; elsewhere it says what to install.
set -u
if command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; then
  exit 0
fi
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
  echo "installing chromium (Debian) for the browser test ..."
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
    || echo "warning: could not install chromium; the browser test will fail with instructions"
else
  echo "warning: chromium missing; install it with: sudo apt-get install chromium"
fi
exit 0
