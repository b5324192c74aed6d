# .github/workflows/ci.yml: the default test suite on GitHub Actions, with SocketCAN run natively.
# The runner's own kernel has vcan (linux-modules-extra): it is loaded and vcan0 created on the
# host; the build and tests run in Debian 12 (the project's platform, package list in
# scripts/setup) in a privileged container on the host network, so the container sees vcan0 and
# the multicast tests can make network namespaces of their own. The QEMU SocketCAN test
# (hal.socketcan_vm) runs too; the native one (hal.socketcan_native) uses the runner's vcan0.
name: ci

on:
  push:
  pull_request:

jobs:
  test:
    runs-on: ubuntu-22.04
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4

      - name: Load vcan on the runner and create vcan0
        run: |
          sudo apt-get update -qq
          sudo apt-get install -y -qq "linux-modules-extra-$(uname -r)" || true
          sudo modprobe -a can can-raw can-dev vcan
          sudo ip link add dev vcan0 type vcan
          sudo ip link set vcan0 up
          ip -details link show vcan0

      - name: Cache the VM's kernel package
        uses: actions/cache@v4
        with:
          path: build/vcan-vm-cache
          key: vcan-vm-kernel-${{ github.run_id }}
          restore-keys: vcan-vm-kernel-

      - name: Build and test in Debian 12
        run: |
          docker run --rm --privileged --network host \
            -v "$PWD:/src" -w /src debian:12 bash -c '
              set -euo pipefail
              apt-get update -qq
              bash scripts/setup
              test -e /sys/class/net/vcan0
              HIP_JOBS=2 scripts/hip test
            '
