#!/usr/bin/python3
"""Every lane loop's AVX2 clone is vector code.

  lane_clones_test.py BINARY

GLINT_LANE_CLONES (src/core/lanes.h) compiles a lane loop for AVX-512, AVX2 and the baseline, and
the loop is only worth it if GCC vectorises it. That stops silently: a __restrict on a helper's
parameter left the preview's codes scalar and 1.6 x as long (stop 37), and in trials a clamp
written with ?: and a helper written as a member function did the same (2.3 x), the bytes right
throughout, so no other test saw it (docs/PERFORMANCE.md). Here each function's "[clone .avx2]"
in the built binary must use ymm registers, but for the few listed below with the reason they
cannot. (core/libm_lanes' clones are for x86-64-v3 rather than AVX2, as they need FMA: their
"[clone .arch_x86_64_v3]" is checked the same way.)
"""
import re
import subprocess
import sys

# Clones that are not 256-bit vector code, and why.
EXPECTED_SCALAR = {
    # a[c][which[j]]: a scatter, which AVX2 does not have; a few lanes per batch.
    'blendLanes(': 'a scatter',
    # Three channels per texel: GCC vectorises the texel's group in 128-bit lanes (SLP).
    'boxRgbLinear(': 'three-channel groups in xmm',
    'boxRgbSrgb(': 'three-channel groups in xmm',
}


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    listing = subprocess.run(['objdump', '-d', '-C', '--no-show-raw-insn', sys.argv[1]], check=True, capture_output=True, text=True).stdout
    clones = {}
    current = None
    for line in listing.splitlines():
        head = re.match(r'^[0-9a-f]+ <(.*)>:$', line)
        if head:
            name = head.group(1)
            current = name if name.endswith('[clone .avx2]') or name.endswith('[clone .arch_x86_64_v3]') else None
            if current is not None:
                clones[current] = 0
        elif current is not None and '%ymm' in line:
            clones[current] += 1
    if not clones:
        sys.exit('no [clone .avx2] functions found: is this GCC with target_clones (GLINT_LANE_CLONES)?')
    scalar = [name for name, ymm in clones.items() if ymm == 0 and not any(key in name for key in EXPECTED_SCALAR)]
    for name, ymm in sorted(clones.items(), key=lambda kv: kv[1]):
        print(f'{ymm:6d} ymm  {name}')
    if scalar:
        print('\nAVX2 or x86-64-v3 clones without a single ymm instruction (the lane loop is no longer vectorised; '
              'check with -fopt-info-vec-missed):', file=sys.stderr)
        for name in scalar:
            print('  ' + name, file=sys.stderr)
        sys.exit(1)
    print(f'\n{len(clones)} AVX2 and x86-64-v3 clones, {len(clones) - len(scalar)} vector code or expected scalar')


main()
