"""The operator station in the browser (`sewt station`): the supervising session (the one
XCP link, host/supervising.py) served to a web page — primary flight display, strip charts,
supervisor panel, stick, calibration, recordings and scenarios — and, as `sewt supervise`
does, to the one-shot verbs on the local API. docs/station.md."""
