#!/usr/bin/env bash
# A throwaway environment with the real LeRobot dataset loader (lerobot 0.4.4, the newest release
# for Python 3.11) to check kinedex-bench's LeRobotDataset v3.0 export. lerobot cannot sit beside
# this project's torch 2.13 and gymnasium >= 1, so it gets a venv of its own: torch 2.14.1 and
# torchvision 0.29.1 (from the machine's local wheels), lerobot without its dependencies plus what
# lerobot.datasets needs, torchcodec to decode video (torchvision 0.29 has no VideoReader) and
# Debian's FFmpeg 5.1 shared libraries for torchcodec. ~2 minutes, ~6 GB.
# Usage: build.sh [VENV]   (default /tmp/kinedex-lerobot-env)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
VENV="${1:-/tmp/kinedex-lerobot-env}"
C="$HERE/constraints.txt"            # the env's full pip freeze, every package pinned
if ! ldconfig -p | grep -q "libavdevice.so.59"; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends libavdevice59 >/dev/null
fi
rm -rf "$VENV"
python3 -m venv "$VENV"
P="$VENV/bin"
"$P/pip" install -q -c "$C" torch==2.14.1 torchvision==0.29.1
"$P/pip" install -q --no-deps lerobot==0.4.4 torchcodec==1.0.0
"$P/pip" install -q -c "$C" datasets==4.8.5 huggingface-hub==0.35.3 accelerate==1.16.0 av==15.1.0 \
  jsonlines==4.0.0 packaging==25.0 pandas==3.1.2 pyarrow==26.0.1 fsspec==2026.2.0 2>&1 \
  | grep -v "dependency conflicts\|requires\|incompatible" || true
"$P/python" -c "from lerobot.datasets.lerobot_dataset import LeRobotDataset; import torchcodec" 
touch "$VENV/.kinedex-ready"
