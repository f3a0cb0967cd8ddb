"""The HamNoSys 4 symbol table: each symbol's name, code point, class and SiGML gestural value.

Facts of HamNoSys 4 (Universität Hamburg): the code points are those of
the HamNoSys Unicode font (private use area U+E000-U+E0F1, plus a few ASCII
punctuation symbols) and the names are the ones SiGML uses as `<ham...>`
tags. The class drives the grammar (hamnosys.lark: one terminal per class)
and the value is what the class means in the gestural model (model.py):
`hamflathand` is class `handshape`, value "flat"; `hamextfingerui` is
`extfidir` "ui"; `hamlrat` is `side` "at"; `hamindexfinger` is `digit` "2".

The bending symbols are named after their glyphs, not the SiGML values:
`hamfingerstraightmod` (U+E010, fingers straight but bent at the base
joint) is SiGML "bent" and `hamfingerbendmod` (U+E011) is "round", as the
public HamNoSys-to-SiGML transforms (JASigning's h2s) map them.

`Tok` is one symbol as it stands in an input string (hamnosys.py makes
them, build.py reads them), so the reader and the builder share it without
importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Symbol:
    """One HamNoSys symbol: `name` ("hamflathand"), `code` (0xE001), `cls` ("handshape"), `value` ("flat")."""

    name: str
    code: int
    cls: str
    value: str

    @property
    def char(self) -> str:
        return chr(self.code)


# code point, name, class, gestural value
_TABLE = """
0020 hamspace punct space
0021 hamexclaim punct exclaim
002C hamcomma punct comma
002E hamfullstop punct fullstop
003F hamquery punct query
007B hamaltbegin punct altbegin
007C hammetaalt punct metaalt
007D hamaltend punct altend
E000 hamfist handshape fist
E001 hamflathand handshape flat
E002 hamfinger2 handshape finger2
E003 hamfinger23 handshape finger23
E004 hamfinger23spread handshape finger23spread
E005 hamfinger2345 handshape finger2345
E006 hampinch12 handshape pinch12
E007 hampinchall handshape pinchall
E008 hampinch12open handshape pinch12open
E009 hamcee12 handshape cee12
E00A hamceeall handshape ceeall
E00B hamceeopen handshape cee12open
E00C hamthumboutmod thumb out
E00D hamthumbacrossmod thumb across
E00E hamthumbopenmod thumb opposed
E010 hamfingerstraightmod bend bent
E011 hamfingerbendmod bend round
E012 hamfingerhookmod bend hooked
E013 hamdoublebent bend dblbent
E014 hamdoublehooked bend dblhooked
E020 hamextfingeru extfidir u
E021 hamextfingerur extfidir ur
E022 hamextfingerr extfidir r
E023 hamextfingerdr extfidir dr
E024 hamextfingerd extfidir d
E025 hamextfingerdl extfidir dl
E026 hamextfingerl extfidir l
E027 hamextfingerul extfidir ul
E028 hamextfingerol extfidir ol
E029 hamextfingero extfidir o
E02A hamextfingeror extfidir or
E02B hamextfingeril extfidir il
E02C hamextfingeri extfidir i
E02D hamextfingerir extfidir ir
E02E hamextfingerui extfidir ui
E02F hamextfingerdi extfidir di
E030 hamextfingerdo extfidir do
E031 hamextfingeruo extfidir uo
E038 hampalmu palmor u
E039 hampalmur palmor ur
E03A hampalmr palmor r
E03B hampalmdr palmor dr
E03C hampalmd palmor d
E03D hampalmdl palmor dl
E03E hampalml palmor l
E03F hampalmul palmor ul
E040 hamhead place head
E041 hamheadtop place headtop
E042 hamforehead place forehead
E043 hameyebrows place eyebrows
E044 hameyes place eyes
E045 hamnose place nose
E046 hamnostrils place nostrils
E047 hamear place ear
E048 hamearlobe place earlobe
E049 hamcheek place cheek
E04A hamlips place lips
E04B hamtongue place tongue
E04C hamteeth place teeth
E04D hamchin place chin
E04E hamunderchin place underchin
E04F hamneck place neck
E050 hamshouldertop place shouldertop
E051 hamshoulders place shoulders
E052 hamchest place chest
E053 hamstomach place stomach
E054 hambelowstomach place belowstomach
E058 hamlrbeside side beside
E059 hamlrat side at
E05A hamcoreftag misc coreftag
E05B hamcorefref misc corefref
E05F hamneutralspace place neutralspace
E060 hamupperarm place upperarm
E061 hamelbow place elbow
E062 hamelbowinside place elbowinside
E063 hamlowerarm place lowerarm
E064 hamwristback handpart wristback
E065 hamwristpulse handpart wristpulse
E066 hamthumbball handpart thumbball
E067 hampalm handpart palm
E068 hamhandback handpart handback
E069 hamthumbside handpart thumbside
E06A hampinkyside handpart pinkyside
E070 hamthumb digit 1
E071 hamindexfinger digit 2
E072 hammiddlefinger digit 3
E073 hamringfinger digit 4
E074 hampinky digit 5
E075 hamfingertip fingerpart tip
E076 hamfingernail fingerpart nail
E077 hamfingerpad fingerpart pad
E078 hamfingermidjoint fingerpart midjoint
E079 hamfingerbase fingerpart base
E07A hamfingerside fingerpart side
E07C hamwristtopulse handpart wristtopulse
E07D hamwristtoback handpart wristtoback
E07E hamwristtothumb handpart wristtothumb
E07F hamwristtopinky handpart wristtopinky
E080 hammoveu move u
E081 hammoveur move ur
E082 hammover move r
E083 hammovedr move dr
E084 hammoved move d
E085 hammovedl move dl
E086 hammovel move l
E087 hammoveul move ul
E088 hammoveol move ol
E089 hammoveo move o
E08A hammoveor move or
E08B hammoveil move il
E08C hammovei move i
E08D hammoveir move ir
E08E hammoveui move ui
E08F hammovedi move di
E090 hammovedo move do
E091 hammoveuo move uo
E092 hamcircleo circle o
E093 hamcirclei circle i
E094 hamcircled circle d
E095 hamcircleu circle u
E096 hamcirclel circle l
E097 hamcircler circle r
E098 hamcircleul circle ul
E099 hamcircledr circle dr
E09A hamcircleur circle ur
E09B hamcircledl circle dl
E09C hamcircleol circle ol
E09D hamcircleir circle ir
E09E hamcircleor circle or
E09F hamcircleil circle il
E0A0 hamcircleui circle ui
E0A1 hamcircledo circle do
E0A2 hamcircleuo circle uo
E0A3 hamcircledi circle di
E0A4 hamfingerplay fingerplay fingerplay
E0A5 hamnodding wrist nodding
E0A6 hamswinging wrist swinging
E0A7 hamtwisting wrist twisting
E0A8 hamstircw wrist stircw
E0A9 hamstirccw wrist stirccw
E0AA hamreplace replace replace
E0AD hammovecross move cross
E0AE hammoveX move X
E0AF hamnomotion nomotion nomotion
E0B0 hamclocku clock u
E0B1 hamclockul clock ul
E0B2 hamclockl clock l
E0B3 hamclockdl clock dl
E0B4 hamclockd clock d
E0B5 hamclockdr clock dr
E0B6 hamclockr clock r
E0B7 hamclockur clock ur
E0B8 hamclockfull clock full
E0B9 hamarcl arc l
E0BA hamarcu arc u
E0BB hamarcr arc r
E0BC hamarcd arc d
E0BD hamwavy zigzag wavy
E0BE hamzigzag zigzag zigzag
E0C0 hamellipseh ellipse h
E0C1 hamellipseur ellipse ur
E0C2 hamellipsev ellipse v
E0C3 hamellipseul ellipse ul
E0C4 hamincreasing growth increasing
E0C5 hamdecreasing growth decreasing
E0C6 hamsmallmod size small
E0C7 hamlargemod size big
E0C8 hamfast manner fast
E0C9 hamslow manner slow
E0CA hamtense manner tense
E0CB hamrest manner rest
E0CC hamhalt manner halt
E0D0 hamclose contact close
E0D1 hamtouch contact touch
E0D2 haminterlock contact interlock
E0D3 hamcross contact cross
E0D4 hamarmextended contact armextended
E0D5 hambehind contact behind
E0D6 hambrushing contact brushing
E0D8 hamrepeatfromstart repeat fromstart
E0D9 hamrepeatfromstartseveral repeat fromstart_several
E0DA hamrepeatcontinue repeat continue
E0DB hamrepeatcontinueseveral repeat continue_several
E0DC hamrepeatreverse repeat reverse
E0DD hamalternatingmotion alternating alternating
E0E0 hamseqbegin seqbegin seqbegin
E0E1 hamseqend seqend seqend
E0E2 hamparbegin parbegin parbegin
E0E3 hamparend parend parend
E0E4 hamfusionbegin fusionbegin fusionbegin
E0E5 hamfusionend fusionend fusionend
E0E6 hambetween between between
E0E7 hamplus plus plus
E0E8 hamsymmpar symmetry par
E0E9 hamsymmlr symmetry lr
E0EA hamnondominant nondominant nondominant
E0EB hamnonipsi misc nonipsi
E0EC hametc misc etc
E0ED hamorirelative misc orirelative
E0F0 hammime misc mime
E0F1 hamversion40 misc version40
"""

SYMBOLS: tuple[Symbol, ...] = tuple(
    Symbol(name, int(code, 16), cls, value)
    for code, name, cls, value in (line.split() for line in _TABLE.strip().splitlines())
)
BY_NAME: dict[str, Symbol] = {s.name: s for s in SYMBOLS}
BY_CHAR: dict[str, Symbol] = {s.char: s for s in SYMBOLS}
CLASSES: frozenset[str] = frozenset(s.cls for s in SYMBOLS)


@dataclass(frozen=True)
class Tok:
    """One symbol of the input: `index` is its 0-based symbol number, `column` its 1-based character column."""

    sym: Symbol
    index: int
    column: int

    @property
    def label(self) -> str:
        return f"symbol {self.index} ({self.sym.name})"
