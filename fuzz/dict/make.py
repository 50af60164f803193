#!/usr/bin/env python3
"""Regenerate the libFuzzer dictionaries from the presets, the test scenarios and the
seed corpus (run from fuzz/): keys and tokens of each format."""
import glob, json, re

def esc(t):
    out = ''
    for ch in t.encode():
        c = chr(ch)
        if c in '\\"':
            out += '\\' + c
        elif 32 <= ch < 127:
            out += c
        else:
            out += '\\x%02X' % ch
    return out

def write(name, toks):
    with open(f'dict/{name}.dict', 'w') as f:
        f.write(f'# libFuzzer dictionary for the {name} target (dict/make.py).\n')
        for t in sorted(set(t for t in toks if t)):
            f.write(f'"{esc(t)}"\n')

NUM = ['0', '-1', '1e308', '-1e308', '1e-320', 'nan', 'inf', '-inf', '+inf', '0.0', '-0.0',
       '1e9', '18446744073709551615', '9223372036854775807']

def toml_toks(files):
    t = []
    for fn in files:
        s = open(fn).read()
        t += re.findall(r'^\s*\[+([A-Za-z0-9_.]+)\]+', s, re.M)
        t += ['[' + x + ']' for x in re.findall(r'^\s*\[([A-Za-z0-9_.]+)\]', s, re.M)]
        t += [k + ' = ' for k in re.findall(r'^\s*([A-Za-z0-9_]+)\s*=', s, re.M)]
        t += re.findall(r'"([A-Za-z0-9_.\-/]+)"', s)
    return t + NUM + ['"', "'", '[', ']', '{', '}', ',', '=', '\n', '#', '[[', ']]', '"""',
                      'true', 'false']

write('lander_scenario', toml_toks(glob.glob('../scenarios/paper-*.toml')
                                   + glob.glob('../crates/radnav-io/tests/scenarios/*.toml')))
write('transit_scenario', toml_toks(glob.glob('../scenarios/transit-*.toml'))
      + ['elements/iss-2008.tle', 'elements/iss-2008.omm.json', 'elements/vallado-leo.tle'])
write('heightmap', NUM + [',', '\n', '#', '1e4', '9000', '-9000'])
write('echoes', NUM + ['t_s,ch1,ch2,ch3\n', ',', '\n', 't_s', 'ch1', 'ch2', 'ch3', '0.002',
                       '-4.000000000'])
omm = json.load(open('../scenarios/elements/iss-2008.omm.json'))
omm = [omm] if isinstance(omm, dict) else omm
write('elements', NUM + ['1 ', '2 ', '0 ', 'U ', '-', '+', '.', '\n', '\r\n', '#', '[', '{', '}',
                         ']', '":', '00000-0', '-11606-4', '99999U', '2008-09-20T12:25:40.104192']
      + ['"' + k + '"' for o in omm for k in o])
keys = set()
def walk(v):
    if isinstance(v, dict):
        for k, x in v.items():
            keys.add(k)
            walk(x)
    elif isinstance(v, list):
        for x in v:
            walk(x)
for fn in glob.glob('corpus/partial/*'):
    walk(json.load(open(fn)))
write('partial', NUM + ['"' + k + '":' for k in keys]
      + ['radnav-montecarlo-partial/1', 'preset:paper-2mps', '[]', '{}', 'null', '"0/2"',
         'seed', 'crt', 'ml'])
