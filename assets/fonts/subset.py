"""Regenerates the two subset fonts of this folder from egui's default fonts.

The web bundle carries its fonts inside the wasm, so every glyph costs
download time. fingercal's text needs Latin, Greek (the paper's symbols) and a
few punctuation and mathematical signs; Cyrillic is kept in the proportional
font so that file names in it still read. Hinting instructions are dropped:
egui's rasteriser then hints with skrifa's autohinter.

    pip install fonttools
    python3 assets/fonts/subset.py ~/.cargo/registry/src/*/epaint_default_fonts-0.37.0/fonts

The Ubuntu Font Licence asks that a modified font be renamed with
"derivative <name>" appended, which `rename` does.
"""

import sys
from pathlib import Path

from fontTools import subset
from fontTools.ttLib import TTFont

HERE = Path(__file__).parent
COMMON = "U+0020-007E,U+00A0-024F,U+0370-03FF,U+2000-206F,U+2070-209F,U+20AC,U+2100-214F,U+2190-21FF,U+2200-22FF,U+2300-23FF,U+25A0-25FF"
FONTS = [
    # (source, output, unicode ranges)
    ("Ubuntu-Light.ttf", "Ubuntu-Light-fingercal.ttf", COMMON + ",U+0400-04FF"),
    # Monospace shows numbers and key names; what it lacks falls back to Ubuntu.
    ("Hack-Regular.ttf", "Hack-Regular-fingercal.ttf", "U+0020-007E,U+00A0-00FF,U+0391-03C9,U+2010-205E,U+2070-209F,U+2190-21FF,U+2200-22FF"),
]


def rename(font: TTFont, suffix: str) -> None:
    for record in font["name"].names:
        if record.nameID in (1, 3, 4, 6, 16):
            text = record.toUnicode()
            sep = "-" if record.nameID == 6 else " "
            record.string = text + sep + suffix.replace(" ", "-" if record.nameID == 6 else " ")


def main(source_dir: str) -> None:
    for source, output, unicodes in FONTS:
        options = subset.Options()
        options.hinting = False
        options.desubroutinize = True
        options.name_IDs = ["*"]
        options.name_languages = ["*"]
        font = subset.load_font(str(Path(source_dir) / source), options)
        subsetter = subset.Subsetter(options)
        subsetter.populate(unicodes=subset.parse_unicodes(unicodes))
        subsetter.subset(font)
        rename(font, "derivative fingercal")
        subset.save_font(font, str(HERE / output), options)
        print(output, (HERE / output).stat().st_size, "bytes")


if __name__ == "__main__":
    main(sys.argv[1])
