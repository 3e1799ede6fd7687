#!/usr/bin/env bash
# What `make demo` runs: the pipeline's stages that exist so far, on data/.
set -euo pipefail
cd "$(dirname "$0")/.."
TANGLED=${TANGLED:-build/apps/tangled/tangled}
echo "== tangled $($TANGLED --version)"
$TANGLED --help
