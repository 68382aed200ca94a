#!/usr/bin/env bash
# Set up everything on a fresh machine: a virtual environment .venv at the
# repository root with agrilogic and all its extras (motion, simulation,
# language model, test tools). Safe to run again; it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip setuptools wheel

# llama-cpp-python builds from source. The default native build uses the AMX
# kernel, which segfaults (ggml_backend_amx_mul_mat) on some CPUs; build a
# portable AVX2 kernel set instead.
export CMAKE_ARGS="${CMAKE_ARGS:--DGGML_NATIVE=OFF -DGGML_AVX=ON -DGGML_AVX2=ON -DGGML_FMA=ON -DGGML_F16C=ON -DGGML_BMI2=ON}"
# torch for the scene-graph generator: on x86_64 the CPU-capable 2.14.1 pair lies on
# this project's machines' disk; elsewhere pip picks what the 'perception' extra allows.
if [ "$(uname -m)" = "x86_64" ]; then
    .venv/bin/python -m pip install --quiet "torch==2.14.1" "torchvision==0.29.1"
fi
.venv/bin/python -m pip install --quiet -e ".[dev,motion,sim,eval,perception,ray,llm,llm-server,ros]"
echo "setup: ok ($(.venv/bin/agrilogic --help >/dev/null && echo 'agrilogic CLI at .venv/bin/agrilogic'))"
