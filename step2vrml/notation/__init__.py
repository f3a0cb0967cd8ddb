"""Sign notation in (HamNoSys 4 strings, SiGML files, lexicons of them), one typed sign model out (model.py).

Modules: `model` (the typed model, SiGML gestural vocabulary), `symbols`
(the HamNoSys 4 symbol table), `hamnosys` (HamNoSys reader), `sigml`
(SiGML reader and gestural writer), `lexicon` (a lexicon of entries, each
read independently).
"""
