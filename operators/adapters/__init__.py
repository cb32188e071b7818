"""The lower floor of the Blender layer: reading and writing Blender data, never an operator.

Rig storage and set-up (rig.py, rig_setup.py), meshes and shape keys (meshes.py, keyframes.py), accessories
(accessories.py, accessory_binding.py, accessory_keys.py), the head turn (head_turn.py), handles and their
markers, the closed-mouth cut, the templates' node graph and channels, caches, live channels, the live writer
(live_avatar.py) and the bake writer (bake_writer.py), the scene's settings read into the core's inputs,
previews and renders. The operators (one level up) call the core and these.
"""
