#!/usr/bin/env bash
# Installs the third-party renderers that ogm-io's renderer tests drive
# (poppler pdftoppm, MuPDF mutool, Ghostscript, Inkscape). Called by .ci/run.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
need=()
command -v pdftoppm >/dev/null 2>&1 || need+=(poppler-utils)
command -v mutool >/dev/null 2>&1 || need+=(mupdf-tools)
command -v gs >/dev/null 2>&1 || need+=(ghostscript)
command -v inkscape >/dev/null 2>&1 || need+=(inkscape)
if [ "${#need[@]}" -eq 0 ]; then
    echo "install-renderers: all renderers already installed"
    exit 0
fi
apt-get update
apt-get install -y --no-install-recommends "${need[@]}"
