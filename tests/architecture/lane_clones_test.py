#!/usr/bin/python3
"""Every lane loop's AVX2 clone is vector code.

  lane_clones_test.py BINARY

GLINT_LANE_CLONES (src/core/lanes.h) compiles a lane loop for AVX-512, AVX2 and the baseline, and
the loop is only worth it if GCC vectorises it. That stops silently: a __restrict on a helper's
parameter left the preview's codes scalar and 1.6 x as long (stop 37), and in trials a clamp
written with ?: and a helper written as a member function did the same (2.3 x), the bytes right
throughout, so no other test saw it (docs/PERFORMANCE.md). Here each function's "[clone .avx2]"
in the built binary must use ymm registers, but for the few listed below with the reason they
cannot, and at least half as many as it had when its count was recorded (RECORDED): a loop that
goes partly scalar keeps some ymm, as lodLanes did when a bool |= made it scalar and the frame
42 % slower (91 → 34 ymm, stop 43). (core/libm_lanes' clones are for x86-64-v3 rather than AVX2, as they need FMA: their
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


# Each clone's ymm instructions when recorded (GCC 12.2, -O2, stop 44), by function name. A change
# that lowers one on purpose (a loop simplified, a path moved out) records the new count here.
RECORDED = {
    'accumulateRow': 4,
    'applyFilter': 102,
    'bilinearLanes': 271,
    'boxGreyAlphaLinear': 148,
    'boxGreyAlphaSrgb': 452,
    'boxGreyLinear': 161,
    'boxGreySrgb': 157,
    'boxRgbaLinear': 133,
    'boxRgbaSrgb': 1093,
    'clipCornersLoop': 10,
    'codeLanes': 108,
    'decodeGreyAlphaLinear': 23,
    'decodeGreyAlphaSrgb': 27,
    'decodeGreyLinear': 23,
    'decodeGreySrgb': 8,
    'decodeRgbLinear': 67,
    'decodeRgbSrgb': 30,
    'decodeRgbaLinear': 23,
    'decodeRgbaSrgb': 114,
    'distancesOfDepths': 18,
    'expVector': 70,
    'fogLanes': 479,
    'horizontalRow': 4,
    'interpolateRun': 503,
    'levelLanes': 375,
    'lodLanes': 95,
    'log2Vector': 78,
    'planesLoop': 302,
    'pngFilterSums': 170,
    'runStarts': 50,
    'shadeLanes': 868,
    'storableComponents3': 64,
    'halfComponents3': 52,
    'vertexStage': 583,
    'writeDepthSpan': 23,
    'zipPredictor': 17,
}


def bare(name):
    """'glint::(anonymous namespace)::lodLanes(…) [clone .avx2]' → 'lodLanes'."""
    return re.sub(r'\(.*', '', name.replace('(anonymous namespace)', '')).split('::')[-1]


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
    shrunk = [(name, ymm, RECORDED[bare(name)]) for name, ymm in clones.items() if bare(name) in RECORDED and 2 * ymm < RECORDED[bare(name)]]
    unrecorded = sorted(bare(name) for name, ymm in clones.items() if ymm > 0 and bare(name) not in RECORDED)
    for name, ymm in sorted(clones.items(), key=lambda kv: kv[1]):
        print(f'{ymm:6d} ymm  {name}')
    if scalar:
        print('\nAVX2 or x86-64-v3 clones without a single ymm instruction (the lane loop is no longer vectorised; '
              'check with -fopt-info-vec-missed):', file=sys.stderr)
        for name in scalar:
            print('  ' + name, file=sys.stderr)
    if shrunk:
        print('\nclones with less than half the ymm instructions recorded for them (part of the lane loop is no longer '
              'vectorised; if on purpose, record the new count in RECORDED):', file=sys.stderr)
        for name, ymm, recorded in shrunk:
            print(f'  {ymm} ymm, recorded {recorded}: {name}', file=sys.stderr)
    if unrecorded:
        print('\nclones with no recorded count (add them to RECORDED): ' + ', '.join(unrecorded))
    if scalar or shrunk:
        sys.exit(1)
    print(f'\n{len(clones)} AVX2 and x86-64-v3 clones, {len(clones) - len(scalar)} vector code or expected scalar')


main()
