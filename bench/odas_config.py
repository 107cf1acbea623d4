#!/usr/bin/env python3
"""ODAS (introlab/odas) config for odaslive made from a Sky-Ear array file.

Usage: bench/odas_config.py ARRAY.yaml RAW_IN POTS_OUT TRACKS_OUT > odas.cfg

ODAS reads RAW_IN (s16le, channels interleaved in the array file's mic order, at the array's
rate) and writes its localised potential sources (SSL) to POTS_OUT and its tracked sources (SST)
to TRACKS_OUT, both as its JSON messages. Everything not set below from the array keeps the
values of ODAS's own shipped configs (config/odaslive/*.cfg, e.g. respeaker_6_mic_array.cfg):
SNE, SSL (4 potential sources per frame, 2 scan levels), SST (Kalman tracker and its
probabilities), SSS (separation and post-filter) and the processing rate, hop and frame
(16 kHz, 128 / 256 samples), which every shipped config uses.

Set here, and why:
  raw.fS, raw.hopSize   the array's rate (48 kHz for circular7); raw.hopSize keeps the
                        processing hop (128 at 16 kHz: 8 ms): 128 x 48000 / 16000 = 384. ODAS
                        resamples raw.fS to general.samplerate.mu itself.
  raw.nBits, nChannels  16-bit PCM, one channel per mic of the array file.
  raw.interface         a file (the recording converted to s16le), instead of a sound card.
  mapping.map           every channel, in the array file's order (1-based).
  speedofsound.mu       the array file's speed_of_sound (343 m/s, the shipped configs' too).
  mics[].mu             the array file's mic positions (body frame: x forward, y left, z up), so
                        ODAS's directions are in the array frame `skyear localize` expects.
  mics[].angle          (180, 180): omnidirectional mics, as ODAS's azimut_cma.cfg writes them
                        (the shipped ReSpeaker configs' (80, 90) models mics facing up on a board).
  spatialfilters        the shipped configs search the hemisphere the board faces, (0, 0, +1)
                        with (80, 90); the array hangs under the UAV facing the ground, where a
                        victim is, so the same filter points down: (0, 0, -1), (80, 90).
  ssl.potential, sst.tracked   JSON to files instead of sockets.
  sss separated / postfiltered, classify   to ODAS's blackhole (the audio is not used).
"""
import os
import sys

import yaml

PROCESS_RATE = 16000   # general.samplerate.mu of every shipped ODAS config
PROCESS_HOP = 128      # general.size.hopSize
PROCESS_FRAME = 256    # general.size.frameSize


def main(argv):
    if len(argv) != 5:
        sys.exit(__doc__.strip().split("\n\n")[1])
    array_file, raw_in, pots_out, tracks_out = argv[1:]
    with open(array_file) as f:
        array = yaml.safe_load(f)
    try:
        rate = int(array["sample_rate"])
        mics = [[float(v) for v in m] for m in array["mics"]]
        c = float(array.get("speed_of_sound", 343.0))
    except (KeyError, TypeError, ValueError) as e:
        sys.exit(f"{array_file}: expected sample_rate, mics (x, y, z each) and speed_of_sound: {e}")
    if any(len(m) != 3 for m in mics) or len(mics) < 2:
        sys.exit(f"{array_file}: expected at least 2 mics of 3 coordinates each")
    if rate % PROCESS_RATE:
        sys.exit(f"{array_file}: sample rate {rate} Hz is not a multiple of ODAS's {PROCESS_RATE} Hz processing rate")
    raw_hop = PROCESS_HOP * rate // PROCESS_RATE

    mic_text = ",\n".join(
        "        {{ mu = ( {:+.6f}, {:+.6f}, {:+.6f} ); sigma2 = ( 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0 ); "
        "direction = ( +0.0, +0.0, -1.0 ); angle = ( 180.0, 180.0 ); }}".format(*m) for m in mics)
    mapping = ", ".join(str(i + 1) for i in range(len(mics)))
    q = lambda p: '"' + os.path.abspath(p).replace('"', '\\"') + '"'
    print(f"""# ODAS config made by bench/odas_config.py from {array_file} (see that script for what it sets).
version = "2.1";

raw: {{
    fS = {rate};
    hopSize = {raw_hop};
    nBits = 16;
    nChannels = {len(mics)};
    interface: {{ type = "file"; path = {q(raw_in)}; }}
}};

mapping: {{ map: ({mapping}); }};

general: {{
    epsilon = 1E-20;
    size: {{ hopSize = {PROCESS_HOP}; frameSize = {PROCESS_FRAME}; }};
    samplerate: {{ mu = {PROCESS_RATE}; sigma2 = 0.01; }};
    speedofsound: {{ mu = {c}; sigma2 = 25.0; }};
    mics = (
{mic_text}
    );
    spatialfilters = (
        {{ direction = ( +0.000, +0.000, -1.000 ); angle = ( 80.0, 90.0 ); }}
    );
    nThetas = 181;
    gainMin = 0.25;
}};

sne: {{ b = 3; alphaS = 0.1; L = 150; delta = 3.0; alphaD = 0.1; }};

ssl: {{
    nPots = 4;
    nMatches = 10;
    probMin = 0.5;
    nRefinedLevels = 1;
    interpRate = 4;
    scans = (
        {{ level = 2; delta = -1; }},
        {{ level = 4; delta = -1; }}
    );
    potential: {{ format = "json"; interface: {{ type = "file"; path = {q(pots_out)}; }}; }};
}};

sst: {{
    mode = "kalman";
    add = "dynamic";
    active = ( {{ weight = 1.0; mu = 0.3; sigma2 = 0.0025 }} );
    inactive = ( {{ weight = 1.0; mu = 0.15; sigma2 = 0.0025 }} );
    sigmaR2_prob = 0.0025;
    sigmaR2_active = 0.0225;
    sigmaR2_target = 0.0025;
    Pfalse = 0.1;
    Pnew = 0.1;
    Ptrack = 0.8;
    theta_new = 0.9;
    N_prob = 5;
    theta_prob = 0.8;
    N_inactive = ( 150, 200, 250, 250 );
    theta_inactive = 0.9;
    kalman: {{ sigmaQ = 0.001; }};
    particle: {{
        nParticles = 1000; st_alpha = 2.0; st_beta = 0.04; st_ratio = 0.5; ve_alpha = 0.05; ve_beta = 0.2;
        ve_ratio = 0.3; ac_alpha = 0.5; ac_beta = 0.2; ac_ratio = 0.2; Nmin = 0.7;
    }};
    target: ();
    tracked: {{ format = "json"; interface: {{ type = "file"; path = {q(tracks_out)}; }}; }};
}};

sss: {{
    mode_sep = "dds";
    mode_pf = "ms";
    gain_sep = 1.0;
    gain_pf = 10.0;
    dds: {{ }};
    dgss: {{ mu = 0.01; lambda = 0.5; }};
    dmvdr: {{ }};
    ms: {{
        alphaPmin = 0.07; eta = 0.5; alphaZ = 0.8; thetaWin = 0.3; alphaWin = 0.3; maxAbsenceProb = 0.9;
        Gmin = 0.01; winSizeLocal = 3; winSizeGlobal = 23; winSizeFrame = 256;
    }};
    ss: {{ Gmin = 0.01; Gmid = 0.9; Gslope = 10.0; }};
    separated: {{ fS = {PROCESS_RATE}; hopSize = {PROCESS_HOP}; nBits = 16; interface: {{ type = "blackhole"; }}; }};
    postfiltered: {{ fS = {PROCESS_RATE}; hopSize = {PROCESS_HOP}; nBits = 16; interface: {{ type = "blackhole"; }}; }};
}};

classify: {{
    frameSize = 1024; winSize = 3; tauMin = 32; tauMax = 200; deltaTauMax = 7; alpha = 0.3; gamma = 0.05;
    phiMin = 0.15; r0 = 0.2;
    category: {{ format = "undefined"; interface: {{ type = "blackhole"; }}; }};
}};""")


if __name__ == "__main__":
    main(sys.argv)
