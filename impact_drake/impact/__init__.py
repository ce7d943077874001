"""The papers' impact mathematics in plain numpy: no Drake, no Context.

Every function takes arrays and returns arrays or small frozen dataclasses.
All vectors are in world coordinates unless a name says otherwise.
"""
