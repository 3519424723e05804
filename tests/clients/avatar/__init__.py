"""The parts of the test avatar builder (tests/clients/build_avatar.py, its command line): families.py (what each
family is: names, eyes, keys, VRM version), geometry.py (the shapes, numpy only), blender.py (modelling, rigging
and export in Blender), gltf_json.py (the exported file's JSON), vrm.py (the VRM families' extension step) and
truth.py (the ground truth beside each avatar)."""
