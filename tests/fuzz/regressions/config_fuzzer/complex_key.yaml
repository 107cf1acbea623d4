frontband_energy:end:
?  mevaluateel:
    n_mels: orp9]+$"

#--set
:ntend.n_fronte_[0n_frames=2fram4d
s=64
