#!/usr/bin/env python3
"""Reduce the nonlinear peer reference (../shared/peers/nonlinear/reference_nl.json,
scipy solve_ivp LSODA at rtol 1e-10, contact / stop times from solve_ivp events) to the
copy the tests read: every 5th stored sample (every 10 ms), every signal, and all the
metadata, summaries (intervals, totals, penetrations) and convergence figures unchanged.

    python3 verify/data/make_reference_nl.py [SOURCE] [DEST]

Standard library only.  The output is deterministic.
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SRC = os.path.join(HERE, '..', '..', '..', 'shared', 'peers', 'nonlinear', 'reference_nl.json')
EVERY = 5


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else SRC
    dst = sys.argv[2] if len(sys.argv) > 2 else os.path.join(HERE, 'reference_nl.json')
    with open(src) as fh:
        ref = json.load(fh)
    out = {k: v for k, v in ref.items() if k != 'cases'}
    out['reduced'] = dict(
        source='reference_nl.json of the nonlinear peers (../shared/peers/nonlinear/)',
        by='verify/data/make_reference_nl.py',
        series_every=EVERY * ref['stored_every'],
        series_dt_s=EVERY * ref['stored_dt_s'])
    out['cases'] = {}
    for name, case in ref['cases'].items():
        c = {k: v for k, v in case.items() if k != 'series'}
        c['series'] = {k: v[::EVERY] for k, v in case['series'].items()}
        out['cases'][name] = c
    with open(dst, 'w') as fh:
        json.dump(out, fh, separators=(',', ':'))
        fh.write('\n')
    print(f'{dst}: {os.path.getsize(dst)} bytes')


if __name__ == '__main__':
    main()
