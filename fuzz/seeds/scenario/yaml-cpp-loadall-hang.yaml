# EAFSÿÿÿÿÿÿ*ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ_f = chi_b = 4.5e3:
  P1: 1
 , chi_h = 0the corrected laws.
nameeÿÿÿÿÿÿÿtrics:
  from: 4
ÿÿÿÿÿÿÿescription:me Etr