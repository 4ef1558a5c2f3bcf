/* bumpy.sl - displaces the surface along its normal by Km times a float
 * texture (the bump map) at (s,t), then recomputes the normal.
 * Written from RISpec 3.2 Appendix A (A.5, "Bumpy shader").
 */

displacement
bumpy(
    float Km = 1;
    string texturename = "")
{
    float amp = Km * float texture(texturename, s, t);

    P += amp * normalize(N);
    N = calculatenormal(P);
}
