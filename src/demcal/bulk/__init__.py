"""The bulk-test layer: what every bulk test (the heap, the drum, a third one) shares.

From the bottom up: the four calibrated parameters checked (`parameters`) and turned into the
engine's contact law (`contact`), particles inserted into a cylinder (`insertion`), a run driven
through its phases to rest (`phases`), the result envelope and its reader (`result`), the
run cache (`cache`) and the stage that validates, reuses or runs a job (`stage`), snapshots
(`snapshot`) and the portable measure helpers (`measure`). A test package (`demcal.heap`,
`demcal.drum`) adds its geometry, protocol, measures and result fields on top; no test imports
another (docs/architecture.md, "Adding a bulk test").

Nothing is imported here, so that a test loads only the modules it uses.
"""
