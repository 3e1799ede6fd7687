#!/usr/bin/env python3
"""Puts scene.svg files side by side in one SVG (5 per row), keeping each drawing's
viewBox. Usage: combine_scenes.py OUT.svg DIR1/scene.svg DIR2/scene.svg ..."""
import re
import sys

out, files = sys.argv[1], sys.argv[2:]
cell, cols = 420, 5
rows = (len(files) + cols - 1) // cols
parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{cols * cell}" height="{rows * cell}">',
         f'<rect width="100%" height="100%" fill="white"/>']
for i, path in enumerate(files):
    text = open(path).read()
    head = re.search(r'<svg[^>]*>', text).group(0)
    view_box = re.search(r'viewBox="([^"]*)"', head).group(1)
    body = text[text.index(head) + len(head):text.rindex('</svg>')]
    x, y = (i % cols) * cell, (i // cols) * cell
    parts.append(f'<svg x="{x + 5}" y="{y + 5}" width="{cell - 10}" height="{cell - 10}" '
                 f'viewBox="{view_box}">{body}</svg>')
parts.append('</svg>\n')
open(out, 'w').write('\n'.join(parts))
